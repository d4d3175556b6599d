// Rasterisation of a World2D onto a one-layer VoxelGrid (mppi/ground_world/rasterize.hpp).
#include "mppi/ground_world/rasterize.hpp"

#include "grid_index.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace mppi {
namespace ground_world {

namespace {

/// Distance from q to the rectangle [x0, x1] x [y0, y1] (0 inside).
double rect_distance(const Vec2& q, double x0, double y0, double x1, double y1) {
  const double dx = std::max({x0 - q.x, 0.0, q.x - x1});
  const double dy = std::max({y0 - q.y, 0.0, q.y - y1});
  return std::hypot(dx, dy);
}

/// Distance between the rectangle and the polygon's boundary.
double rect_polygon_boundary_distance(const std::vector<Vec2>& v, double x0, double y0, double x1, double y1) {
  const Vec2 c[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  double d = std::numeric_limits<double>::infinity();
  const std::size_t n = v.size();
  for (std::size_t i = 0, pi = n - 1; i < n; pi = i++) {
    for (int k = 0; k < 4; ++k) d = std::min(d, segment_segment_distance(v[pi], v[i], c[k], c[(k + 1) % 4]));
  }
  return d;
}

}  // namespace

bool grid_geometry_for(const Rect& r, double resolution, GridGeometry* out, std::string* error) {
  if (!r.is_valid(error)) return false;
  if (!std::isfinite(resolution) || !(resolution > 0.0)) {
    if (error) *error = "grid resolution must be > 0 [m]; e.g. 0.05";
    return false;
  }
  const double nx = std::ceil(r.width() / resolution - 1e-9), ny = std::ceil(r.height() / resolution - 1e-9);
  if (!(nx * ny <= static_cast<double>(GridGeometry::kMaxCells))) {
    if (error) *error = "grid of " + std::to_string(nx * ny) + " cells is too large; raise the resolution";
    return false;
  }
  GridGeometry g;
  g.size = {std::max(1, static_cast<int>(nx)), std::max(1, static_cast<int>(ny)), 1};
  g.resolution = {resolution, resolution, resolution};
  g.origin = {r.min_x, r.min_y, 0.0};
  if (!g.IsValid(error)) return false;
  *out = g;
  return true;
}

bool rasterize(const World2D& world, const RasterOptions& opt, VoxelGrid* grid, std::string* error) {
  const GridGeometry& g = grid->geometry();
  if (g.size[2] != 1) {
    if (error)
      *error = "ground map grid must have one layer (nz == 1), got nz = " + std::to_string(g.size[2]) +
               "; build it with grid_geometry_for()";
    return false;
  }
  if (!std::isfinite(opt.inflation) || opt.inflation < 0.0) {
    if (error) *error = "raster inflation must be >= 0 [m]; use 0 for none";
    return false;
  }
  const int nx = g.size[0], ny = g.size[1];
  const double ox = g.origin[0], oy = g.origin[1], rx = g.resolution[0], ry = g.resolution[1];
  const double infl = opt.inflation;
  const bool conservative = opt.mode == RasterMode::kConservative;
  std::int8_t* cells = grid->mutable_data();
  std::fill(cells, cells + static_cast<std::size_t>(nx) * ny, static_cast<std::int8_t>(Cell::kFree));
  const auto occ = static_cast<std::int8_t>(Cell::kOccupied);

  ClipScratch scratch;
  for (const Obstacle& o : world.obstacles()) {
    // Cells that can be affected: the obstacle's box grown by the inflation.
    const int ix0 = std::max(0, floor_clamped((o.aabb[0] - infl - ox) / rx, -1, nx) - 1);
    const int iy0 = std::max(0, floor_clamped((o.aabb[1] - infl - oy) / ry, -1, ny) - 1);
    const int ix1 = std::min(nx - 1, floor_clamped((o.aabb[2] + infl - ox) / rx, -1, nx) + 1);
    const int iy1 = std::min(ny - 1, floor_clamped((o.aabb[3] + infl - oy) / ry, -1, ny) + 1);
    if (ix0 > ix1 || iy0 > iy1) continue;
    for (int iy = iy0; iy <= iy1; ++iy) {
      const double y0 = oy + iy * ry, y1 = y0 + ry;
      for (int ix = ix0; ix <= ix1; ++ix) {
        std::int8_t& cell = cells[static_cast<std::size_t>(iy) * nx + ix];
        if (cell == occ) continue;
        const double x0 = ox + ix * rx, x1 = x0 + rx;
        bool hit = false;
        if (!conservative) {
          const Vec2 c{x0 + 0.5 * rx, y0 + 0.5 * ry};
          const double d = o.kind == ObstacleKind::kCircle
                               ? circle_signed_distance(o.circle, c)
                               : polygon_signed_distance(o.vertices.data(), o.vertices.size(), c);
          hit = d <= infl;
        } else if (o.kind == ObstacleKind::kCircle) {
          const double d = rect_distance(o.circle.center, x0, y0, x1, y1) - o.circle.radius;
          hit = infl > 0.0 ? d <= infl : d < 0.0;
        } else {
          hit = polygon_rect_overlap_area(o.vertices.data(), o.vertices.size(), x0, y0, x1, y1, &scratch) > 0.0;
          if (!hit && infl > 0.0) hit = rect_polygon_boundary_distance(o.vertices, x0, y0, x1, y1) <= infl;
        }
        if (hit) cell = occ;
      }
    }
  }

  if (opt.walls && world.has_bounds() && world.outside() == Outside::kWall) {
    const Rect& b = world.rect();
    for (int iy = 0; iy < ny; ++iy) {
      const double y0 = oy + iy * ry, y1 = y0 + ry;
      for (int ix = 0; ix < nx; ++ix) {
        const double x0 = ox + ix * rx, x1 = x0 + rx;
        // Depth of the cell (its centre, or its farthest-reaching point) inside the bounds.
        double inner;
        if (!conservative) {
          inner = world.obstacle_distance(World2D::kWall, {x0 + 0.5 * rx, y0 + 0.5 * ry});
        } else {
          inner = std::min(std::min(x0 - b.min_x, b.max_x - x1), std::min(y0 - b.min_y, b.max_y - y1));
        }
        const bool hit = conservative ? (infl > 0.0 ? inner <= infl : inner < 0.0) : inner <= infl;
        if (hit) cells[static_cast<std::size_t>(iy) * nx + ix] = occ;
      }
    }
  }
  return true;
}

}  // namespace ground_world
}  // namespace mppi
