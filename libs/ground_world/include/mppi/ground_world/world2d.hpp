// mppi/ground_world/world2d.hpp - the exact 2D world of a ground-robot scenario.
//
// Part of the ground world library (libs/ground_world, docs/ground_world.md).
// A World2D holds circles, oriented boxes and simple polygons (each with an
// id, its index in insertion order) and optional bounds: a rectangle outside
// which the world is either free or a wall (an obstacle with id kWall). All
// queries are exact (closed-form per shape) and const, so one world may be
// queried from several threads once built; none allocates. Obstacles are
// closed sets: touching counts as collision.
//
// build_index() adds a uniform bucket grid over the obstacles that the
// queries use to visit only nearby obstacles (same results, fewer tests);
// adding an obstacle drops it. load_obstacle_file() and add_forest() build it.
//
// It is also a WorldGeometry (mppi/world/geometry.hpp), so a map source can
// hand it to a simulator through MapSource::geometry(): distance(p) and
// collides(p, r) read p[0], p[1] (z is ignored).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/ground_world/shapes.hpp"
#include "mppi/world/geometry.hpp"

namespace mppi {
namespace ground_world {

enum class ObstacleKind { kCircle, kBox, kPolygon };

/// One obstacle. A box also carries its corners in `vertices` (counter-clockwise),
/// so boxes and polygons share the polygon queries.
struct Obstacle {
  ObstacleKind kind = ObstacleKind::kCircle;
  Circle circle;               ///< kCircle
  Box box;                     ///< kBox
  std::vector<Vec2> vertices;  ///< kBox (4 corners), kPolygon (>= 3), counter-clockwise
  std::array<double, 4> aabb{0, 0, 0, 0};  ///< min x, min y, max x, max y [m]
};

/// An axis-aligned rectangle [min_x, max_x] x [min_y, max_y] [m].
struct Rect {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  bool contains(const Vec2& p) const {
    return p.x >= min_x && p.x <= max_x && p.y >= min_y && p.y <= max_y;
  }
  double width() const { return max_x - min_x; }
  double height() const { return max_y - min_y; }
  /// min < max on both axes and every value finite; one-line reason otherwise.
  bool is_valid(std::string* why) const;
};

/// What lies outside the bounds.
enum class Outside { kFree, kWall };

/// A robot footprint: a circle about the robot's origin or a simple polygon in
/// the robot frame (x forward, y left). Build with circle() or polygon().
class Footprint {
 public:
  /// Most vertices a polygon footprint may have (queries keep them on the stack).
  static constexpr std::size_t kMaxVertices = 64;
  Footprint() = default;
  /// A disc of `radius` [m] (>= 0; 0 is a point robot).
  static Footprint circle(double radius);
  /// A simple polygon (3 to kMaxVertices points, any orientation). False + a
  /// one-line reason otherwise; *out is left unchanged.
  static bool polygon(const std::vector<Vec2>& points, Footprint* out, std::string* error);

  bool is_circle() const { return vertices_.empty(); }
  double radius() const { return radius_; }  ///< circle radius, or the polygon's circumradius about the origin
  const std::vector<Vec2>& vertices() const { return vertices_; }  ///< counter-clockwise, robot frame

 private:
  double radius_ = 0.0;
  std::vector<Vec2> vertices_;
};

class World2D : public WorldGeometry {
 public:
  /// Obstacle ids returned by the queries besides obstacle indices.
  static constexpr int kNone = -1;  ///< nothing (free space everywhere, or nothing hit)
  static constexpr int kWall = -2;  ///< the outside of the bounds, with Outside::kWall

  /// Result of a distance query: signed distance [m] (negative inside) and
  /// the obstacle it refers to (kNone when the world is empty).
  struct Nearest {
    double distance;
    int obstacle;
  };
  /// Result of a ray cast: distance to the first hit [m] (+infinity when
  /// nothing is hit within the range) and the obstacle hit (kNone if none).
  struct Hit {
    double distance;
    int obstacle;
  };

  World2D() = default;

  // ---- building ----
  /// Adds an obstacle; returns its id, or kNone + a one-line reason for a bad
  /// shape (non-finite values, radius or sizes <= 0, a polygon that is not simple).
  int add_circle(const Circle& c, std::string* error);
  int add_box(const Box& b, std::string* error);
  int add_polygon(const std::vector<Vec2>& points, std::string* error);
  /// Bounds and what lies outside them. False + reason for an invalid rectangle.
  bool set_bounds(const Rect& r, Outside outside, std::string* error);
  void clear_bounds() { has_bounds_ = false; }
  void clear();
  /// Buckets the obstacles (by bounding box) into square cells of
  /// `cell_size` [m]; 0 picks sqrt(area / obstacles) over their bounding box.
  /// Worth it from a few tens of obstacles on.
  void build_index(double cell_size = 0.0);
  bool has_index() const { return index_.nx > 0; }

  // ---- contents ----
  std::size_t size() const { return obstacles_.size(); }
  const Obstacle& obstacle(int id) const { return obstacles_[static_cast<std::size_t>(id)]; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  bool has_bounds() const { return has_bounds_; }
  const Rect& rect() const { return rect_; }
  Outside outside() const { return outside_; }
  /// Bounds if set, else the bounding box of the obstacles (all zero when empty).
  Rect extent() const;

  // ---- exact queries ----
  // A non-finite point or pose gives a NaN distance with kNone (inside(): false).
  /// p inside (or on) an obstacle or in the wall.
  bool inside(const Vec2& p) const;
  /// Signed distance to the nearest obstacle surface (the wall included) and
  /// which one. Outside every obstacle this is the exact Euclidean distance;
  /// inside, minus the depth into the obstacle whose surface is nearest among
  /// those containing p (where obstacles overlap, a lower bound on the depth
  /// into their union). +infinity with kNone for an empty world.
  Nearest nearest(const Vec2& p) const;
  double signed_distance(const Vec2& p) const { return nearest(p).distance; }
  /// Signed distance to one obstacle (id >= 0) or to the wall (kWall).
  double obstacle_distance(int id, const Vec2& p) const;
  /// First hit along origin + t (cos angle, sin angle), 0 <= t <= max_range.
  /// An origin inside an obstacle hits it at distance 0.
  Hit ray_cast(const Vec2& origin, double angle, double max_range) const;
  /// Same with a unit direction vector (dx, dy).
  Hit ray_cast(const Vec2& origin, const Vec2& unit_dir, double max_range) const;

  // ---- footprints (a simulator calls these every step) ----
  /// Minimum clearance of the footprint at `pose`: the exact distance between
  /// the footprint and the nearest obstacle (the wall included) and which one.
  /// <= 0 in collision: for a circle footprint or a circle obstacle, minus the
  /// penetration depth; for two polygons, minus the deepest vertex of either
  /// inside the other (0 when their edges cross with no vertex inside).
  /// +infinity with kNone for an empty world.
  Nearest clearance(const Footprint& fp, const Pose2& pose) const;
  /// The footprint at `pose` touches or overlaps an obstacle or the wall
  /// (clearance(fp, pose).distance <= 0; a non-finite pose counts as a collision).
  bool collides(const Footprint& fp, const Pose2& pose) const;
  /// Clearance of the footprint from one obstacle (id >= 0) or the wall.
  double obstacle_clearance(int id, const Footprint& fp, const Pose2& pose) const;

  // ---- WorldGeometry ----
  double distance(const double* p) const override { return signed_distance({p[0], p[1]}); }
  bool collides(const double* p, double radius) const override {
    return signed_distance({p[0], p[1]}) <= radius;
  }
  /// extent() in x and y, 0 in z.
  std::array<double, 6> bounds() const override;
  /// One line per obstacle: "circle cx cy r", "box cx cy sx sy yaw",
  /// "polygon n x0 y0 ... x(n-1) y(n-1)"; then "bounds min_x min_y max_x max_y
  /// free|wall" when bounds are set.
  std::vector<std::string> primitives() const override;

 private:
  int add(Obstacle o);
  double wall_distance(const Vec2& p) const;
  double wall_clearance(const Footprint& fp, const Pose2& pose) const;
  /// Calls f(id) for every obstacle whose box meets [x0, x1] x [y0, y1]
  /// (some more than once); all of them without an index.
  template <class F>
  void for_each_near(double x0, double y0, double x1, double y1, F&& f) const;
  /// Window search: f over the obstacles near p within a window growing from
  /// one cell until stop(window half-size) holds or the window covers all.
  template <class F, class Stop>
  void search_from(const Vec2& p, F&& f, Stop&& stop) const;
  struct Index {
    double x0 = 0, y0 = 0, cell = 1;
    int nx = 0, ny = 0;
    std::vector<std::uint32_t> start;  ///< bucket b's items: items[start[b] .. start[b+1])
    std::vector<int> items;
  };
  Index index_;
  std::vector<Obstacle> obstacles_;
  Rect rect_;
  bool has_bounds_ = false;
  Outside outside_ = Outside::kFree;
};

}  // namespace ground_world
}  // namespace mppi
