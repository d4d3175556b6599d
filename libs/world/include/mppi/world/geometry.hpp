// mppi/world/geometry.hpp - exact ground-truth geometry of a world.
//
// Part of the world library (libs/world) that map sources with exact
// geometry (`forest`, `grid_file`) and the simulators share. The core passes
// a world's geometry from the `world` map source (MapSource::geometry()) to
// the transport (InitContext::geometry) without looking inside.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace mppi {

class PlanarGeometry;  // mppi/world/planar.hpp

/// Exact ground-truth geometry (for a simulator's collision checks and plots).
class WorldGeometry {
 public:
  virtual ~WorldGeometry() = default;
  /// Signed distance from p to the nearest obstacle surface, ground included [m].
  virtual double distance(const double* p) const = 0;
  /// Does a sphere of `radius` at p touch an obstacle or the ground?
  virtual bool collides(const double* p, double radius) const { return distance(p) < radius; }
  /// Axis-aligned bounds of the world (for plots), min then max.
  virtual std::array<double, 6> bounds() const = 0;
  /// A short description of every primitive, for plots: one line each,
  /// "cylinder x0 y0 z0 x1 y1 z1 r" (axis end points and radius).
  virtual std::vector<std::string> primitives() const { return {}; }
  /// The planar queries (ray casts, footprint clearance) of a 2D world, or
  /// null when the world has none (mppi/world/planar.hpp).
  virtual const PlanarGeometry* planar() const { return nullptr; }
};

/// Writes primitives() one per line to `path` (world_primitives.txt beside a
/// run's outputs). False + reason on failure.
bool write_primitives(const WorldGeometry& geometry, const std::string& path, std::string* error);

}  // namespace mppi
