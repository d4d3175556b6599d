// The exact 2D shape queries of mppi/ground_world/shapes.hpp.
#include "mppi/ground_world/shapes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mppi {
namespace ground_world {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double cross(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }
double dot(const Vec2& a, const Vec2& b) { return a.x * b.x + a.y * b.y; }
Vec2 sub(const Vec2& a, const Vec2& b) { return {a.x - b.x, a.y - b.y}; }
/// Orientation of c relative to the directed line a -> b: > 0 left, < 0 right, 0 on it.
double orient(const Vec2& a, const Vec2& b, const Vec2& c) { return cross(sub(b, a), sub(c, a)); }
int sign(double v) { return (v > 0) - (v < 0); }
/// c (collinear with a, b) lies within the bounding box of [a, b].
bool within(const Vec2& a, const Vec2& b, const Vec2& c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
         c.y <= std::max(a.y, b.y);
}
bool on_segment(const Vec2& q, const Vec2& a, const Vec2& b) {
  return orient(a, b, q) == 0.0 && within(a, b, q);
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

Vec2 transform(const Pose2& pose, const Vec2& p) {
  return transform(pose, p, std::cos(pose.yaw), std::sin(pose.yaw));
}

std::array<Vec2, 4> box_corners(const Box& box) {
  const Pose2 pose{box.center.x, box.center.y, box.yaw};
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  const double hx = 0.5 * box.size.x, hy = 0.5 * box.size.y;
  return {transform(pose, {-hx, -hy}, c, s), transform(pose, {hx, -hy}, c, s),
          transform(pose, {hx, hy}, c, s), transform(pose, {-hx, hy}, c, s)};
}

double polygon_signed_area(const Vec2* p, std::size_t n) {
  double a = 0.0;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) a += cross(p[j], p[i]);
  return 0.5 * a;
}

bool segments_intersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const int o1 = sign(orient(a, b, c)), o2 = sign(orient(a, b, d));
  const int o3 = sign(orient(c, d, a)), o4 = sign(orient(c, d, b));
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && within(a, b, c)) return true;
  if (o2 == 0 && within(a, b, d)) return true;
  if (o3 == 0 && within(c, d, a)) return true;
  if (o4 == 0 && within(c, d, b)) return true;
  return false;
}

double point_segment_distance(const Vec2& q, const Vec2& a, const Vec2& b) {
  const Vec2 ab = sub(b, a), aq = sub(q, a);
  const double len2 = dot(ab, ab);
  double t = len2 > 0.0 ? dot(aq, ab) / len2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  const double dx = a.x + t * ab.x - q.x, dy = a.y + t * ab.y - q.y;
  return std::sqrt(dx * dx + dy * dy);
}

double segment_segment_distance(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  if (segments_intersect(a, b, c, d)) return 0.0;
  return std::min(std::min(point_segment_distance(a, c, d), point_segment_distance(b, c, d)),
                  std::min(point_segment_distance(c, a, b), point_segment_distance(d, a, b)));
}

bool polygon_is_simple(const Vec2* p, std::size_t n, std::string* why) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (n < 3) return fail("a polygon needs at least 3 points, got " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(p[i].x) || !std::isfinite(p[i].y))
      return fail("point " + std::to_string(i) + " is not finite");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    if (p[i].x == p[j].x && p[i].y == p[j].y)
      return fail("points " + std::to_string(i) + " and " + std::to_string(j) + " are equal");
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec2& c = p[j];
      const Vec2& d = p[(j + 1) % n];
      const bool next = j == i + 1, wrap = i == 0 && j == n - 1;
      if (next || wrap) {
        // Neighbours share one vertex; they must not overlap beyond it.
        const Vec2 e1 = sub(b, a), e2 = sub(d, c);
        if (cross(e1, e2) == 0.0 && dot(e1, e2) < 0.0)
          return fail("edges " + std::to_string(i) + " and " + std::to_string(j) +
                      " fold back on each other");
        // The far ends must not lie on the other edge (collinear overlap).
        const Vec2& far_i = next ? a : b;
        const Vec2& far_j = next ? d : c;
        if (on_segment(far_j, a, b) || on_segment(far_i, c, d))
          return fail("edges " + std::to_string(i) + " and " + std::to_string(j) + " overlap");
        continue;
      }
      if (segments_intersect(a, b, c, d)) {
        // Report a point of contact.
        Vec2 at = c;
        const double den = cross(sub(b, a), sub(d, c));
        if (den != 0.0) {
          const double t = cross(sub(c, a), sub(d, c)) / den;
          at = {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
        }
        return fail("edges " + std::to_string(i) + " and " + std::to_string(j) + " cross at (" +
                    fmt(at.x) + ", " + fmt(at.y) + ")");
      }
    }
  }
  if (polygon_signed_area(p, n) == 0.0) return fail("the polygon has zero area");
  return true;
}

bool point_in_polygon(const Vec2* p, std::size_t n, const Vec2& q) {
  bool inside = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    if (on_segment(q, p[j], p[i])) return true;
    if ((p[i].y > q.y) != (p[j].y > q.y)) {
      const double x = p[j].x + (q.y - p[j].y) * (p[i].x - p[j].x) / (p[i].y - p[j].y);
      if (q.x < x) inside = !inside;
    }
  }
  return inside;
}

double polygon_signed_distance(const Vec2* p, std::size_t n, const Vec2& q) {
  double d = kInf;
  bool inside = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    d = std::min(d, point_segment_distance(q, p[j], p[i]));
    if ((p[i].y > q.y) != (p[j].y > q.y)) {
      const double x = p[j].x + (q.y - p[j].y) * (p[i].x - p[j].x) / (p[i].y - p[j].y);
      if (q.x < x) inside = !inside;
    }
  }
  return inside ? -d : d;
}

double circle_signed_distance(const Circle& c, const Vec2& q) {
  return std::hypot(q.x - c.center.x, q.y - c.center.y) - c.radius;
}

double ray_segment(const Vec2& origin, const Vec2& dir, const Vec2& a, const Vec2& b) {
  const Vec2 r = sub(b, a), w = sub(a, origin);
  const double den = cross(dir, r);
  if (den == 0.0) {
    if (cross(w, dir) != 0.0) return kInf;  // parallel, apart
    const double ta = dot(w, dir), tb = dot(sub(b, origin), dir);
    if (ta < 0.0 && tb < 0.0) return kInf;
    if (ta < 0.0 || tb < 0.0) return 0.0;  // origin on the segment
    return std::min(ta, tb);
  }
  const double t = cross(w, r) / den;
  const double u = cross(w, dir) / den;
  if (t < 0.0 || u < 0.0 || u > 1.0) return kInf;
  return t;
}

double ray_circle(const Vec2& origin, const Vec2& dir, const Circle& c) {
  const Vec2 m = sub(origin, c.center);
  const double b = dot(m, dir);
  const double cc = dot(m, m) - c.radius * c.radius;
  if (cc <= 0.0) return 0.0;
  if (b > 0.0) return kInf;
  const double disc = b * b - cc;
  if (disc < 0.0) return kInf;
  return std::max(0.0, -b - std::sqrt(disc));
}

double polygon_rect_overlap_area(const Vec2* p, std::size_t n, double x0, double y0, double x1,
                                 double y1, ClipScratch* scratch) {
  std::vector<Vec2>& in = scratch->a;
  std::vector<Vec2>& out = scratch->b;
  in.assign(p, p + n);
  // Four half-planes: x >= x0, x <= x1, y >= y0, y <= y1.
  for (int k = 0; k < 4 && !in.empty(); ++k) {
    auto value = [k, x0, x1, y0, y1](const Vec2& v) {
      switch (k) {
        case 0: return v.x - x0;
        case 1: return x1 - v.x;
        case 2: return v.y - y0;
        default: return y1 - v.y;
      }
    };
    out.clear();
    const std::size_t m = in.size();
    for (std::size_t i = 0; i < m; ++i) {
      const Vec2& cur = in[i];
      const Vec2& prev = in[(i + m - 1) % m];
      const double vc = value(cur), vp = value(prev);
      if (vc >= 0.0) {
        if (vp < 0.0) {
          const double t = vp / (vp - vc);
          out.push_back({prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)});
        }
        out.push_back(cur);
      } else if (vp >= 0.0) {
        const double t = vp / (vp - vc);
        out.push_back({prev.x + t * (cur.x - prev.x), prev.y + t * (cur.y - prev.y)});
      }
    }
    in.swap(out);
  }
  if (in.size() < 3) return 0.0;
  return std::abs(polygon_signed_area(in.data(), in.size()));
}

}  // namespace ground_world
}  // namespace mppi
