// World2D and Footprint (mppi/ground_world/world2d.hpp).
#include "mppi/ground_world/world2d.hpp"

#include "grid_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mppi {
namespace ground_world {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finite(double v) { return std::isfinite(v); }

/// Distance from p to an axis-aligned box (0 inside).
double aabb_distance(const std::array<double, 4>& b, const Vec2& p) {
  const double dx = std::max({b[0] - p.x, 0.0, p.x - b[2]});
  const double dy = std::max({b[1] - p.y, 0.0, p.y - b[3]});
  return std::hypot(dx, dy);
}

/// Slab test: entry distance of the ray into the box, or +infinity if it misses
/// within [0, t_max].
double ray_aabb(const Vec2& o, const Vec2& d, const std::array<double, 4>& b, double t_max) {
  double t0 = 0.0, t1 = t_max;
  const double lo[2] = {b[0], b[1]}, hi[2] = {b[2], b[3]};
  const double oo[2] = {o.x, o.y}, dd[2] = {d.x, d.y};
  for (int k = 0; k < 2; ++k) {
    if (dd[k] == 0.0) {
      if (oo[k] < lo[k] || oo[k] > hi[k]) return kInf;
      continue;
    }
    double a = (lo[k] - oo[k]) / dd[k], c = (hi[k] - oo[k]) / dd[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return kInf;
  }
  return t0;
}

std::array<double, 4> aabb_of(const std::vector<Vec2>& v) {
  std::array<double, 4> b{kInf, kInf, -kInf, -kInf};
  for (const auto& p : v) {
    b[0] = std::min(b[0], p.x);
    b[1] = std::min(b[1], p.y);
    b[2] = std::max(b[2], p.x);
    b[3] = std::max(b[3], p.y);
  }
  return b;
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

/// Clearance between two polygons given counter-clockwise (see World2D::clearance).
double polygon_polygon_clearance(const Vec2* a, std::size_t na, const Vec2* b, std::size_t nb) {
  bool touch = false;
  double d = kInf;
  for (std::size_t i = 0, pi = na - 1; i < na && !touch; pi = i++) {
    for (std::size_t j = 0, pj = nb - 1; j < nb; pj = j++) {
      if (segments_intersect(a[pi], a[i], b[pj], b[j])) {
        touch = true;
        break;
      }
    }
  }
  if (!touch) touch = point_in_polygon(b, nb, a[0]) || point_in_polygon(a, na, b[0]);
  if (!touch) {
    for (std::size_t i = 0; i < na; ++i) {
      for (std::size_t j = 0, pj = nb - 1; j < nb; pj = j++)
        d = std::min(d, point_segment_distance(a[i], b[pj], b[j]));
    }
    for (std::size_t j = 0; j < nb; ++j) {
      for (std::size_t i = 0, pi = na - 1; i < na; pi = i++)
        d = std::min(d, point_segment_distance(b[j], a[pi], a[i]));
    }
    return d;
  }
  double depth = 0.0;
  for (std::size_t i = 0; i < na; ++i) depth = std::max(depth, -polygon_signed_distance(b, nb, a[i]));
  for (std::size_t j = 0; j < nb; ++j) depth = std::max(depth, -polygon_signed_distance(a, na, b[j]));
  return -depth;
}

/// Keeps the smaller distance; on a tie the wall, then the lower id (the
/// result does not depend on the order obstacles are visited in).
template <class N>
void update(N* best, double d, int id) {
  if (d < best->distance || (d == best->distance && best->obstacle >= 0 && id < best->obstacle)) *best = {d, id};
}

/// The footprint's vertices at a pose, on the caller's stack.
struct Placed {
  Vec2 v[Footprint::kMaxVertices];
  std::size_t n = 0;
  Placed(const Footprint& fp, const Pose2& pose) {
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    n = fp.vertices().size();
    for (std::size_t i = 0; i < n; ++i) v[i] = transform(pose, fp.vertices()[i], c, s);
  }
};

double clearance_placed(const Obstacle& o, const Footprint& fp, const Pose2& pose,
                        const Placed* placed) {
  const Vec2 c{pose.x, pose.y};
  if (fp.is_circle()) {
    if (o.kind == ObstacleKind::kCircle) return circle_signed_distance(o.circle, c) - fp.radius();
    return polygon_signed_distance(o.vertices.data(), o.vertices.size(), c) - fp.radius();
  }
  if (o.kind == ObstacleKind::kCircle)
    return polygon_signed_distance(placed->v, placed->n, o.circle.center) - o.circle.radius;
  return polygon_polygon_clearance(placed->v, placed->n, o.vertices.data(), o.vertices.size());
}

}  // namespace

// ---- Rect, Footprint ----

bool Rect::is_valid(std::string* why) const {
  if (!finite(min_x) || !finite(min_y) || !finite(max_x) || !finite(max_y)) {
    if (why) *why = "bounds must be finite numbers";
    return false;
  }
  if (!(min_x < max_x) || !(min_y < max_y)) {
    if (why)
      *why = "bounds must have min < max on both axes (x [" + num(min_x) + ", " + num(max_x) +
             "], y [" + num(min_y) + ", " + num(max_y) + "])";
    return false;
  }
  return true;
}

Footprint Footprint::circle(double radius) {
  Footprint f;
  f.radius_ = std::max(0.0, radius);
  return f;
}

bool Footprint::polygon(const std::vector<Vec2>& points, Footprint* out, std::string* error) {
  if (points.size() > kMaxVertices) {
    if (error)
      *error = "footprint has " + std::to_string(points.size()) + " points, at most " +
               std::to_string(kMaxVertices) + " are supported; simplify the outline";
    return false;
  }
  std::string why;
  if (!polygon_is_simple(points.data(), points.size(), &why)) {
    if (error) *error = "footprint is not a simple polygon: " + why + "; list its corners in order around it";
    return false;
  }
  Footprint f;
  f.vertices_ = points;
  if (polygon_signed_area(points.data(), points.size()) < 0.0)
    std::reverse(f.vertices_.begin(), f.vertices_.end());
  for (const auto& p : f.vertices_) f.radius_ = std::max(f.radius_, std::hypot(p.x, p.y));
  *out = std::move(f);
  return true;
}

// ---- building ----

int World2D::add(Obstacle o) {
  index_ = Index{};
  obstacles_.push_back(std::move(o));
  return static_cast<int>(obstacles_.size() - 1);
}

int World2D::add_circle(const Circle& c, std::string* error) {
  if (!finite(c.center.x) || !finite(c.center.y) || !finite(c.radius)) {
    if (error) *error = "circle values must be finite numbers";
    return kNone;
  }
  if (!(c.radius > 0.0)) {
    if (error) *error = "circle radius must be > 0 [m], got " + num(c.radius);
    return kNone;
  }
  Obstacle o;
  o.kind = ObstacleKind::kCircle;
  o.circle = c;
  o.aabb = {c.center.x - c.radius, c.center.y - c.radius, c.center.x + c.radius, c.center.y + c.radius};
  return add(std::move(o));
}

int World2D::add_box(const Box& b, std::string* error) {
  if (!finite(b.center.x) || !finite(b.center.y) || !finite(b.size.x) || !finite(b.size.y) ||
      !finite(b.yaw)) {
    if (error) *error = "box values must be finite numbers";
    return kNone;
  }
  if (!(b.size.x > 0.0) || !(b.size.y > 0.0)) {
    if (error) *error = "box size must be > 0 [m] on both sides, got [" + num(b.size.x) + ", " + num(b.size.y) + "]";
    return kNone;
  }
  Obstacle o;
  o.kind = ObstacleKind::kBox;
  o.box = b;
  const auto corners = box_corners(b);
  o.vertices.assign(corners.begin(), corners.end());
  o.aabb = aabb_of(o.vertices);
  return add(std::move(o));
}

int World2D::add_polygon(const std::vector<Vec2>& points, std::string* error) {
  std::string why;
  if (!polygon_is_simple(points.data(), points.size(), &why)) {
    if (error) *error = "polygon is not simple: " + why;
    return kNone;
  }
  Obstacle o;
  o.kind = ObstacleKind::kPolygon;
  o.vertices = points;
  if (polygon_signed_area(points.data(), points.size()) < 0.0)
    std::reverse(o.vertices.begin(), o.vertices.end());
  o.aabb = aabb_of(o.vertices);
  return add(std::move(o));
}

bool World2D::set_bounds(const Rect& r, Outside outside, std::string* error) {
  if (!r.is_valid(error)) return false;
  rect_ = r;
  outside_ = outside;
  has_bounds_ = true;
  return true;
}

void World2D::clear() {
  index_ = Index{};
  obstacles_.clear();
  has_bounds_ = false;
  outside_ = Outside::kFree;
  rect_ = Rect{};
}

Rect World2D::extent() const {
  if (has_bounds_) return rect_;
  if (obstacles_.empty()) return Rect{};
  Rect r{kInf, kInf, -kInf, -kInf};
  for (const auto& o : obstacles_) {
    r.min_x = std::min(r.min_x, o.aabb[0]);
    r.min_y = std::min(r.min_y, o.aabb[1]);
    r.max_x = std::max(r.max_x, o.aabb[2]);
    r.max_y = std::max(r.max_y, o.aabb[3]);
  }
  return r;
}

// ---- index ----

void World2D::build_index(double cell) {
  index_ = Index{};
  if (obstacles_.empty()) return;
  Rect e{kInf, kInf, -kInf, -kInf};
  for (const auto& o : obstacles_) {
    e.min_x = std::min(e.min_x, o.aabb[0]);
    e.min_y = std::min(e.min_y, o.aabb[1]);
    e.max_x = std::max(e.max_x, o.aabb[2]);
    e.max_y = std::max(e.max_y, o.aabb[3]);
  }
  const double w = std::max(e.width(), 1e-9), h = std::max(e.height(), 1e-9);
  const double n = static_cast<double>(obstacles_.size());
  if (!std::isfinite(cell) || !(cell > 0.0)) cell = std::sqrt(w * h / n);
  cell = std::max(cell, 1e-6 * std::max(w, h));
  while ((w / cell + 1.0) * (h / cell + 1.0) > 4.0 * n + 64.0) cell *= 1.5;
  Index& ix = index_;
  ix.x0 = e.min_x;
  ix.y0 = e.min_y;
  ix.cell = cell;
  ix.nx = std::max(1, static_cast<int>(std::ceil(w / cell)));
  ix.ny = std::max(1, static_cast<int>(std::ceil(h / cell)));
  const std::size_t buckets = static_cast<std::size_t>(ix.nx) * ix.ny;
  auto bx = [&](double x) { return floor_clamped((x - ix.x0) / cell, 0, ix.nx - 1); };
  auto by = [&](double y) { return floor_clamped((y - ix.y0) / cell, 0, ix.ny - 1); };
  std::vector<std::uint32_t> count(buckets + 1, 0);
  for (const auto& o : obstacles_) {
    for (int y = by(o.aabb[1]); y <= by(o.aabb[3]); ++y)
      for (int x = bx(o.aabb[0]); x <= bx(o.aabb[2]); ++x) ++count[static_cast<std::size_t>(y) * ix.nx + x + 1];
  }
  for (std::size_t b = 0; b < buckets; ++b) count[b + 1] += count[b];
  ix.start = count;
  ix.items.assign(count[buckets], 0);
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const Obstacle& o = obstacles_[i];
    for (int y = by(o.aabb[1]); y <= by(o.aabb[3]); ++y)
      for (int x = bx(o.aabb[0]); x <= bx(o.aabb[2]); ++x)
        ix.items[count[static_cast<std::size_t>(y) * ix.nx + x]++] = static_cast<int>(i);
  }
}

template <class F>
void World2D::for_each_near(double x0, double y0, double x1, double y1, F&& f) const {
  const Index& ix = index_;
  if (ix.nx == 0) {
    for (std::size_t i = 0; i < obstacles_.size(); ++i) f(static_cast<int>(i));
    return;
  }
  const double gx1 = ix.x0 + ix.nx * ix.cell, gy1 = ix.y0 + ix.ny * ix.cell;
  if (x1 < ix.x0 || y1 < ix.y0 || x0 > gx1 || y0 > gy1) return;
  auto cx = [&](double x) { return floor_clamped((x - ix.x0) / ix.cell, 0, ix.nx - 1); };
  auto cy = [&](double y) { return floor_clamped((y - ix.y0) / ix.cell, 0, ix.ny - 1); };
  const int bx0 = cx(x0), bx1 = cx(x1), by0 = cy(y0), by1 = cy(y1);
  for (int y = by0; y <= by1; ++y) {
    for (int x = bx0; x <= bx1; ++x) {
      const std::size_t b = static_cast<std::size_t>(y) * ix.nx + x;
      for (std::uint32_t k = ix.start[b]; k < ix.start[b + 1]; ++k) f(ix.items[k]);
    }
  }
}

template <class F, class Stop>
void World2D::search_from(const Vec2& p, F&& f, Stop&& stop) const {
  const Index& ix = index_;
  if (ix.nx == 0) {
    for (std::size_t i = 0; i < obstacles_.size(); ++i) f(static_cast<int>(i));
    return;
  }
  const double gx1 = ix.x0 + ix.nx * ix.cell, gy1 = ix.y0 + ix.ny * ix.cell;
  for (double r = ix.cell;; r *= 2.0) {
    for_each_near(p.x - r, p.y - r, p.x + r, p.y + r, f);
    // Anything not visited lies outside the window: farther than r from p.
    if (stop(r)) return;
    if (p.x - r <= ix.x0 && p.y - r <= ix.y0 && p.x + r >= gx1 && p.y + r >= gy1) return;
  }
}

// ---- queries ----

double World2D::wall_distance(const Vec2& p) const {
  const Rect& r = rect_;
  if (p.x > r.min_x && p.x < r.max_x && p.y > r.min_y && p.y < r.max_y)
    return std::min(std::min(p.x - r.min_x, r.max_x - p.x), std::min(p.y - r.min_y, r.max_y - p.y));
  const double dx = std::max({r.min_x - p.x, 0.0, p.x - r.max_x});
  const double dy = std::max({r.min_y - p.y, 0.0, p.y - r.max_y});
  return -std::hypot(dx, dy);
}

bool World2D::inside(const Vec2& p) const {
  if (!finite(p.x) || !finite(p.y)) return false;
  if (has_bounds_ && outside_ == Outside::kWall && wall_distance(p) <= 0.0) return true;
  bool in = false;
  for_each_near(p.x, p.y, p.x, p.y, [&](int id) {
    const Obstacle& o = obstacles_[static_cast<std::size_t>(id)];
    if (in || p.x < o.aabb[0] || p.x > o.aabb[2] || p.y < o.aabb[1] || p.y > o.aabb[3]) return;
    in = o.kind == ObstacleKind::kCircle ? circle_signed_distance(o.circle, p) <= 0.0
                                          : point_in_polygon(o.vertices.data(), o.vertices.size(), p);
  });
  return in;
}

double World2D::obstacle_distance(int id, const Vec2& p) const {
  if (id == kWall) return wall_distance(p);
  const Obstacle& o = obstacle(id);
  if (o.kind == ObstacleKind::kCircle) return circle_signed_distance(o.circle, p);
  return polygon_signed_distance(o.vertices.data(), o.vertices.size(), p);
}

World2D::Nearest World2D::nearest(const Vec2& p) const {
  if (!finite(p.x) || !finite(p.y)) return {std::nan(""), kNone};
  Nearest best{kInf, kNone};
  if (has_bounds_ && outside_ == Outside::kWall) best = {wall_distance(p), kWall};
  search_from(
      p,
      [&](int id) {
        const Obstacle& o = obstacles_[static_cast<std::size_t>(id)];
        if (aabb_distance(o.aabb, p) > best.distance && best.distance >= 0.0) return;
        update(&best, obstacle_distance(id, p), id);
      },
      [&](double r) { return best.distance <= r; });
  return best;
}

World2D::Hit World2D::ray_cast(const Vec2& origin, double angle, double max_range) const {
  return ray_cast(origin, Vec2{std::cos(angle), std::sin(angle)}, max_range);
}

World2D::Hit World2D::ray_cast(const Vec2& o, const Vec2& d, double max_range) const {
  if (!finite(o.x) || !finite(o.y) || !finite(d.x) || !finite(d.y) || std::isnan(max_range))
    return {std::nan(""), kNone};
  Hit best{kInf, kNone};
  double limit = max_range;
  if (has_bounds_ && outside_ == Outside::kWall) {
    if (wall_distance(o) <= 0.0) return {0.0, kWall};
    double t = kInf;
    if (d.x > 0) t = std::min(t, (rect_.max_x - o.x) / d.x);
    if (d.x < 0) t = std::min(t, (rect_.min_x - o.x) / d.x);
    if (d.y > 0) t = std::min(t, (rect_.max_y - o.y) / d.y);
    if (d.y < 0) t = std::min(t, (rect_.min_y - o.y) / d.y);
    if (t <= limit) {
      best = {t, kWall};
      limit = t;
    }
  }
  auto test = [&](int id) {
    const Obstacle& ob = obstacles_[static_cast<std::size_t>(id)];
    if (ray_aabb(o, d, ob.aabb, limit) > limit) return;
    double t = kInf;
    if (ob.kind == ObstacleKind::kCircle) {
      t = ray_circle(o, d, ob.circle);
    } else {
      const Vec2* v = ob.vertices.data();
      const std::size_t n = ob.vertices.size();
      if (point_in_polygon(v, n, o)) {
        t = 0.0;
      } else {
        for (std::size_t k = 0, pk = n - 1; k < n; pk = k++) t = std::min(t, ray_segment(o, d, v[pk], v[k]));
      }
    }
    if (t <= limit && (t < best.distance || (t == best.distance && best.obstacle >= 0 && id < best.obstacle))) {
      best = {t, id};
      limit = t;
    }
  };
  const Index& ix = index_;
  if (ix.nx == 0) {
    for (std::size_t i = 0; i < obstacles_.size(); ++i) test(static_cast<int>(i));
    return best;
  }
  // Walk the buckets along the ray (Amanatides-Woo) from where it enters the
  // index; stop once a hit lies within the buckets already visited.
  const std::array<double, 4> grid{ix.x0, ix.y0, ix.x0 + ix.nx * ix.cell, ix.y0 + ix.ny * ix.cell};
  const double t_in = ray_aabb(o, d, grid, limit);
  if (!(t_in <= limit)) return best;
  const Vec2 e{o.x + t_in * d.x, o.y + t_in * d.y};
  int bx = floor_clamped((e.x - ix.x0) / ix.cell, 0, ix.nx - 1);
  int by = floor_clamped((e.y - ix.y0) / ix.cell, 0, ix.ny - 1);
  const int sx = d.x > 0 ? 1 : -1, sy = d.y > 0 ? 1 : -1;
  const double tdx = d.x != 0 ? ix.cell / std::abs(d.x) : kInf, tdy = d.y != 0 ? ix.cell / std::abs(d.y) : kInf;
  double tmx = d.x > 0 ? (ix.x0 + (bx + 1) * ix.cell - o.x) / d.x : d.x < 0 ? (ix.x0 + bx * ix.cell - o.x) / d.x : kInf;
  double tmy = d.y > 0 ? (ix.y0 + (by + 1) * ix.cell - o.y) / d.y : d.y < 0 ? (ix.y0 + by * ix.cell - o.y) / d.y : kInf;
  for (int step = 0; step < ix.nx + ix.ny + 2; ++step) {
    const std::size_t b = static_cast<std::size_t>(by) * ix.nx + bx;
    for (std::uint32_t k = ix.start[b]; k < ix.start[b + 1]; ++k) test(ix.items[k]);
    const double t_exit = std::min(tmx, tmy);
    if (best.distance <= t_exit || t_exit > limit) break;
    if (tmx < tmy) {
      tmx += tdx;
      bx += sx;
    } else {
      tmy += tdy;
      by += sy;
    }
    if (bx < 0 || by < 0 || bx >= ix.nx || by >= ix.ny) break;
  }
  return best;
}

double World2D::wall_clearance(const Footprint& fp, const Pose2& pose) const {
  if (fp.is_circle()) return wall_distance({pose.x, pose.y}) - fp.radius();
  // The bounds are convex: the distance from a polygon inside them to their
  // outside, and the deepest point outside, are both at a vertex.
  const Placed placed(fp, pose);
  double d = kInf;
  for (std::size_t i = 0; i < placed.n; ++i) d = std::min(d, wall_distance(placed.v[i]));
  return d;
}

double World2D::obstacle_clearance(int id, const Footprint& fp, const Pose2& pose) const {
  if (id == kWall) return wall_clearance(fp, pose);
  if (fp.is_circle()) return clearance_placed(obstacle(id), fp, pose, nullptr);
  const Placed placed(fp, pose);
  return clearance_placed(obstacle(id), fp, pose, &placed);
}

World2D::Nearest World2D::clearance(const Footprint& fp, const Pose2& pose) const {
  if (!finite(pose.x) || !finite(pose.y) || !finite(pose.yaw)) return {std::nan(""), kNone};
  Nearest best{kInf, kNone};
  if (has_bounds_ && outside_ == Outside::kWall) best = {wall_clearance(fp, pose), kWall};
  const Vec2 c{pose.x, pose.y};
  const double reach = fp.radius();
  const Placed placed(fp, pose);
  const Placed* pp = fp.is_circle() ? nullptr : &placed;
  search_from(
      c,
      [&](int id) {
        const Obstacle& o = obstacles_[static_cast<std::size_t>(id)];
        if (aabb_distance(o.aabb, c) - reach > best.distance && best.distance >= 0.0) return;
        update(&best, clearance_placed(o, fp, pose, pp), id);
      },
      [&](double r) { return best.distance <= r - reach; });
  return best;
}

bool World2D::collides(const Footprint& fp, const Pose2& pose) const {
  return !(clearance(fp, pose).distance > 0.0);
}

std::array<double, 6> World2D::bounds() const {
  const Rect r = extent();
  return {r.min_x, r.min_y, 0.0, r.max_x, r.max_y, 0.0};
}

std::vector<std::string> World2D::primitives() const {
  std::vector<std::string> out;
  out.reserve(obstacles_.size() + 1);
  for (const auto& o : obstacles_) {
    std::string line;
    switch (o.kind) {
      case ObstacleKind::kCircle:
        line = "circle " + num(o.circle.center.x) + " " + num(o.circle.center.y) + " " + num(o.circle.radius);
        break;
      case ObstacleKind::kBox:
        line = "box " + num(o.box.center.x) + " " + num(o.box.center.y) + " " + num(o.box.size.x) + " " +
               num(o.box.size.y) + " " + num(o.box.yaw);
        break;
      case ObstacleKind::kPolygon:
        line = "polygon " + std::to_string(o.vertices.size());
        for (const auto& v : o.vertices) line += " " + num(v.x) + " " + num(v.y);
        break;
    }
    out.push_back(std::move(line));
  }
  if (has_bounds_)
    out.push_back("bounds " + num(rect_.min_x) + " " + num(rect_.min_y) + " " + num(rect_.max_x) + " " +
                  num(rect_.max_y) + (outside_ == Outside::kWall ? " wall" : " free"));
  return out;
}

}  // namespace ground_world
}  // namespace mppi
