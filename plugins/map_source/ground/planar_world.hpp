// planar_world.hpp - a World2D offered to other plugin libraries.
//
// PlanarWorld owns the exact 2D world of a ground scenario and exposes it
// through virtual interfaces only: WorldGeometry (distance, bounds,
// primitives) and PlanarGeometry (exact ray casts and footprint clearance,
// mppi/world/planar.hpp). The lidar map source and the ground simulator call
// these; none of them casts to this class.
#pragma once

#include <vector>

#include "mppi/ground_world/world2d.hpp"
#include "mppi/world/geometry.hpp"
#include "mppi/world/planar.hpp"

namespace mppi {
namespace maps {

class PlanarWorld final : public WorldGeometry, public PlanarGeometry {
 public:
  explicit PlanarWorld(ground_world::World2D world) : world_(std::move(world)) {}
  const ground_world::World2D& world() const { return world_; }

  // WorldGeometry
  double distance(const double* p) const override { return world_.distance(p); }
  bool collides(const double* p, double radius) const override { return world_.collides(p, radius); }
  std::array<double, 6> bounds() const override { return world_.bounds(); }
  std::vector<std::string> primitives() const override { return world_.primitives(); }
  const PlanarGeometry* planar() const override { return this; }

  // PlanarGeometry
  double ray_cast(double x, double y, double dx, double dy, double max_range) const override;
  /// Polygon footprints are kept per calling thread (rebuilt when the
  /// vertices change), so repeated queries allocate nothing.
  double footprint_clearance(double x, double y, double yaw, const double* vertices, int n,
                             double radius) const override;

 private:
  ground_world::World2D world_;
};

}  // namespace maps
}  // namespace mppi
