// mppi/costmap2d/footprint.hpp - robot footprints (polygon or circle) and their
// cost on a costmap, as Nav2's footprint utilities and FootprintCollisionChecker.
//
// A polygon footprint is given in the robot frame (x forward, y left) [m], as
// Nav2's `footprint` parameter "[[x0, y0], [x1, y1], ...]"; a circle by
// `robot_radius` [m].
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"

namespace mppi {
namespace costmap2d {

struct Point2 {
  double x = 0.0, y = 0.0;
};
using Polygon = std::vector<Point2>;

/// At least 3 vertices, all finite, no two consecutive vertices equal, simple
/// (no two edges intersect except consecutive edges at their shared vertex),
/// non-zero area. One-line reason naming the offending edges on failure, e.g.
/// "footprint edges 0 (v0-v1) and 2 (v2-v3) intersect at (0.1, 0.2): ...".
bool validate_footprint(const Polygon& fp, std::string* error);

/// Nav2's footprint string "[[x, y], [x, y], ...]" -> polygon (validated).
bool parse_footprint(const std::string& text, Polygon* out, std::string* error);

/// Nav2's calculateMinAndMaxDistances: inscribed = the minimum over vertices
/// and edges of the distance from the origin (the robot centre) to the vertex
/// or edge segment; circumscribed = the maximum vertex distance.
void footprint_radii(const Polygon& fp, double* inscribed, double* circumscribed);

/// Footprint placed at (x, y, yaw) in the world.
void transform_footprint(const Polygon& fp, double x, double y, double yaw, Polygon* out);

/// Nav2's FootprintCollisionChecker::footprintCost: the maximum cell value
/// along the footprint's edges (Bresenham lines between the vertices' cells),
/// LETHAL_OBSTACLE if a vertex is off the map; stops at the first lethal cell.
/// The interior is not visited (Nav2 relies on the inflation for it).
/// `world` is the footprint already placed in the world frame.
std::uint8_t footprint_cost(const Costmap2D& map, const Polygon& world);
/// transform_footprint() then footprint_cost(); `scratch` avoids allocation
/// once it has the footprint's size.
std::uint8_t footprint_cost_at(const Costmap2D& map, const Polygon& fp, double x, double y,
                               double yaw, Polygon* scratch);

/// Circle footprint: the maximum over the cells whose centre lies within
/// `radius` of (x, y), and the cell holding (x, y); LETHAL_OBSTACLE if (x, y)
/// is off the map; off-map cells of the disc take the map's outside value.
std::uint8_t circle_cost(const Costmap2D& map, double x, double y, double radius);

/// Nav2's line iterator (Bresenham, both end cells included): calls
/// f(ix, iy) for each cell; stops early when f returns false. Returns false if
/// stopped early.
template <class F>
bool for_each_line_cell(int x0, int y0, int x1, int y1, F&& f) {
  int dx = x1 > x0 ? x1 - x0 : x0 - x1, dy = y1 > y0 ? y1 - y0 : y0 - y1;
  const int sx = x1 >= x0 ? 1 : -1, sy = y1 >= y0 ? 1 : -1;
  int err = dx - dy;
  int x = x0, y = y0;
  while (true) {
    if (!f(x, y)) return false;
    if (x == x1 && y == y1) return true;
    const int e2 = 2 * err;
    if (e2 > -dy) {
      err -= dy;
      x += sx;
    }
    if (e2 < dx) {
      err += dx;
      y += sy;
    }
  }
}

}  // namespace costmap2d
}  // namespace mppi
