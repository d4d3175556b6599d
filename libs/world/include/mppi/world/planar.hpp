// mppi/world/planar.hpp - exact queries of a planar (ground-robot) world.
//
// Part of the world library (libs/world). A WorldGeometry whose obstacles are
// 2D (a ground world) may also offer these queries through
// WorldGeometry::planar(): a virtual interface declared here, so that map
// sources and simulators in other plugin libraries reach the exact geometry
// without a dynamic_cast (each plugin library has its own copy of a static
// library's type information). Coordinates are the world's x and y [m].
#pragma once

namespace mppi {

class PlanarGeometry {
 public:
  virtual ~PlanarGeometry() = default;
  /// Distance [m] along the ray from (x, y) in the unit direction (dx, dy) to
  /// the first obstacle surface within max_range, +infinity when nothing is
  /// hit; 0 from inside an obstacle.
  virtual double ray_cast(double x, double y, double dx, double dy, double max_range) const = 0;
  /// Exact clearance [m] of a footprint at pose (x, y, yaw): the distance to the
  /// nearest obstacle, <= 0 when touching or overlapping one (minus the
  /// penetration depth where known). The footprint is a disc of `radius`
  /// about the pose (n == 0) or the polygon of n >= 3 vertices (x0, y0, x1,
  /// y1, ...) in the robot frame. +infinity in an empty world. Queries with
  /// the same footprint allocate nothing after the first.
  virtual double footprint_clearance(double x, double y, double yaw, const double* vertices, int n,
                                     double radius) const = 0;
};

}  // namespace mppi
