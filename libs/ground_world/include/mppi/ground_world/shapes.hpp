// mppi/ground_world/shapes.hpp - the 2D shapes of a ground world and their exact queries.
//
// Part of the ground world library (libs/ground_world, docs/ground_world.md).
// Everything is in double precision, in metres and radians, in the world's
// x-y plane (yaw counter-clockwise from +x). Polygons are simple (no two edges
// touch except neighbours at their shared vertex), stored counter-clockwise.
// Distances are signed: negative inside a shape, zero on its boundary.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace mppi {
namespace ground_world {

struct Vec2 {
  double x = 0.0, y = 0.0;
};

/// A pose in the plane: position [m] and heading [rad].
struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

struct Circle {
  Vec2 center;
  double radius = 0.0;  ///< [m], > 0
};

/// An oriented box: centre, full side lengths along its own x and y axes, heading.
struct Box {
  Vec2 center;
  Vec2 size;         ///< [m], both > 0
  double yaw = 0.0;  ///< [rad]
};

/// Point p of a frame at `pose`, in world coordinates.
inline Vec2 transform(const Pose2& pose, const Vec2& p, double c, double s) {
  return {pose.x + c * p.x - s * p.y, pose.y + s * p.x + c * p.y};
}
Vec2 transform(const Pose2& pose, const Vec2& p);

/// The four corners of a box, counter-clockwise.
std::array<Vec2, 4> box_corners(const Box& box);

/// Signed area (counter-clockwise positive) of the polygon p[0..n-1].
double polygon_signed_area(const Vec2* p, std::size_t n);

/// Simple polygon check: n >= 3, finite coordinates, no repeated or zero-length
/// edge, no edge folding back on its neighbour, no two other edges touching,
/// non-zero area. False + a one-line reason ("edges 1 and 3 cross at (2, 0.5)",
/// edge i runs from point i to point i+1, 0-based) otherwise.
bool polygon_is_simple(const Vec2* p, std::size_t n, std::string* why);

/// Closed segments [a, b] and [c, d] share at least one point.
bool segments_intersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);

/// Distance from q to the closed segment [a, b].
double point_segment_distance(const Vec2& q, const Vec2& a, const Vec2& b);

/// Distance between two closed segments (0 when they intersect).
double segment_segment_distance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);

/// q inside or on the boundary of the simple polygon p[0..n-1].
bool point_in_polygon(const Vec2* p, std::size_t n, const Vec2& q);

/// Signed distance from q to the boundary of the simple polygon (negative inside).
double polygon_signed_distance(const Vec2* p, std::size_t n, const Vec2& q);

/// Signed distance from q to a circle (negative inside).
double circle_signed_distance(const Circle& c, const Vec2& q);

/// First t >= 0 with origin + t * dir on the closed segment [a, b] (dir a unit
/// vector), or +infinity. A ray running along the segment hits at its nearer end.
double ray_segment(const Vec2& origin, const Vec2& dir, const Vec2& a, const Vec2& b);

/// First t >= 0 with origin + t * dir in the closed disc (0 when origin is
/// inside), or +infinity; dir a unit vector.
double ray_circle(const Vec2& origin, const Vec2& dir, const Circle& c);

/// Area of the intersection of the simple polygon p with the axis-aligned
/// rectangle [x0, x1] x [y0, y1] (Sutherland-Hodgman clipping; exact for any
/// simple polygon since the clip window is convex). `scratch` is reused
/// between calls (no allocation once it has grown).
struct ClipScratch {
  std::vector<Vec2> a, b;
};
double polygon_rect_overlap_area(const Vec2* p, std::size_t n, double x0, double y0, double x1,
                                 double y1, ClipScratch* scratch);

}  // namespace ground_world
}  // namespace mppi
