// mppi/ground_world/rasterize.hpp - a World2D onto the core's occupancy grid.
//
// Part of the ground world library (libs/ground_world, docs/ground_world.md).
// Ground maps are VoxelGrids with one layer (nz == 1); cell (ix, iy) covers
// [ox + ix rx, ox + (ix+1) rx] x [oy + iy ry, oy + (iy+1) ry].
#pragma once

#include <string>

#include "mppi/ground_world/world2d.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace ground_world {

enum class RasterMode {
  /// Occupied where the cell's centre is within `inflation` of an obstacle
  /// (signed distance <= inflation; inside or on it when inflation is 0).
  kCenter,
  /// Occupied where the cell overlaps an obstacle with positive area, or
  /// (inflation > 0) comes within `inflation` of one: never misses an
  /// obstacle, however thin.
  kConservative,
};

struct RasterOptions {
  RasterMode mode = RasterMode::kCenter;
  double inflation = 0.0;  ///< grow every obstacle by this radius [m] (>= 0)
  /// With Outside::kWall, cells in (or, with inflation, near) the wall are occupied.
  bool walls = true;
};

/// A one-layer geometry covering `r` with square cells of `resolution` [m]
/// (size rounded up; z: one layer of `resolution` at z = 0). False + reason
/// for an invalid rectangle or resolution, or too many cells.
bool grid_geometry_for(const Rect& r, double resolution, GridGeometry* out, std::string* error);

/// Writes every cell of `grid` (its geometry is kept; nz must be 1): occupied
/// per `options`, free elsewhere. Marks the grid all dirty. False + a one-line
/// reason (nz != 1, negative inflation) with the grid unchanged.
bool rasterize(const World2D& world, const RasterOptions& options, VoxelGrid* grid, std::string* error);

}  // namespace ground_world
}  // namespace mppi
