// cylinder_world.hpp - exact geometry of a world made of axis-aligned finite
// cylinders standing on the ground plane z = ground, and its rasterisation
// into a VoxelGrid.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mppi/voxel_grid.hpp"
#include "mppi/world/geometry.hpp"

namespace mppi {
namespace maps {

/// A finite solid cylinder whose axis is parallel to x (0), y (1) or z (2).
struct Cylinder {
  int axis = 2;                       ///< 0 = x, 1 = y, 2 = z
  std::array<double, 3> a{0, 0, 0};   ///< axis start point (a[axis] <= b[axis])
  std::array<double, 3> b{0, 0, 0};   ///< axis end point (equal to a off the axis)
  double radius = 0.0;
  /// Signed distance from p to the cylinder's surface (negative inside).
  double distance(const double* p) const;
};

class CylinderWorld : public WorldGeometry {
 public:
  CylinderWorld() = default;
  CylinderWorld(std::vector<Cylinder> cylinders, std::array<double, 6> bounds, double ground)
      : cylinders_(std::move(cylinders)), bounds_(bounds), ground_(ground) {}

  /// Exact signed distance to the nearest cylinder or to the ground plane.
  double distance(const double* p) const override;
  std::array<double, 6> bounds() const override { return bounds_; }
  /// "cylinder x0 y0 z0 x1 y1 z1 r" per cylinder, then "ground z".
  std::vector<std::string> primitives() const override;

  const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  double ground() const { return ground_; }
  /// Distance to the nearest cylinder only (ground ignored).
  double obstacle_distance(const double* p) const;

  /// Marks occupied every cell of `grid` touched by a cylinder grown by
  /// `inflation` (radially and at both ends); other cells are left alone.
  void rasterize(VoxelGrid& grid, double inflation) const;

 private:
  std::vector<Cylinder> cylinders_;
  std::array<double, 6> bounds_{0, 0, 0, 0, 0, 0};
  double ground_ = 0.0;
};

}  // namespace maps
}  // namespace mppi
