// footprint.cpp - footprint validation, radii and costs.
#include "mppi/costmap2d/footprint.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace mppi {
namespace costmap2d {
namespace {

double cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

bool on_segment(const Point2& p, const Point2& a, const Point2& b) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

// Segments ab and cd share at least one point; *at gets one of them.
bool segments_intersect(const Point2& a, const Point2& b, const Point2& c, const Point2& d, Point2* at) {
  const double d1 = cross(c, d, a), d2 = cross(c, d, b), d3 = cross(a, b, c), d4 = cross(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    const double t = d1 / (d1 - d2);
    *at = {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
    return true;
  }
  if (d1 == 0 && on_segment(a, c, d)) return *at = a, true;
  if (d2 == 0 && on_segment(b, c, d)) return *at = b, true;
  if (d3 == 0 && on_segment(c, a, b)) return *at = c, true;
  if (d4 == 0 && on_segment(d, a, b)) return *at = d, true;
  return false;
}

double distance_to_segment(double px, double py, const Point2& a, const Point2& b) {
  const double vx = b.x - a.x, vy = b.y - a.y;
  const double len2 = vx * vx + vy * vy;
  double t = len2 > 0 ? ((px - a.x) * vx + (py - a.y) * vy) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(px - (a.x + t * vx), py - (a.y + t * vy));
}

std::string edge_name(std::size_t i, std::size_t n) {
  return std::to_string(i) + " (v" + std::to_string(i) + "-v" + std::to_string((i + 1) % n) + ")";
}

}  // namespace

bool validate_footprint(const Polygon& fp, std::string* error) {
  std::ostringstream os;
  const std::size_t n = fp.size();
  auto fail = [&]() {
    if (error) *error = os.str();
    return false;
  };
  if (n < 3) {
    os << "footprint has " << n << " points: a polygon needs at least 3 ([[x, y], [x, y], [x, y]])";
    return fail();
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(fp[i].x) || !std::isfinite(fp[i].y)) {
      os << "footprint point " << i << " (" << fp[i].x << ", " << fp[i].y << ") is not finite";
      return fail();
    }
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = fp[i];
    const Point2& b = fp[(i + 1) % n];
    if (a.x == b.x && a.y == b.y) {
      os << "footprint edge " << edge_name(i, n) << " has zero length (points " << i << " and "
         << (i + 1) % n << " are equal): remove the repeated point";
      return fail();
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      const Point2 &a = fp[i], &b = fp[(i + 1) % n], &c = fp[j], &d = fp[(j + 1) % n];
      Point2 at;
      if (adjacent) {
        // Consecutive edges share one vertex; they overlap if collinear and
        // folding back on each other.
        const Point2& shared = (j == i + 1) ? b : a;
        const Point2& p = (j == i + 1) ? a : b;
        const Point2& q = (j == i + 1) ? d : c;
        if (cross(shared, p, q) == 0 &&
            (p.x - shared.x) * (q.x - shared.x) + (p.y - shared.y) * (q.y - shared.y) > 0) {
          os << "footprint edges " << edge_name(i, n) << " and " << edge_name(j, n)
             << " overlap (the outline folds back): the polygon must be simple";
          return fail();
        }
        continue;
      }
      if (segments_intersect(a, b, c, d, &at)) {
        os << "footprint edges " << edge_name(i, n) << " and " << edge_name(j, n)
           << " intersect at (" << at.x << ", " << at.y
           << "): the polygon must be simple; list the points in order around the outline";
        return fail();
      }
    }
  }
  double area2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) area2 += fp[i].x * fp[(i + 1) % n].y - fp[(i + 1) % n].x * fp[i].y;
  if (area2 == 0.0) {
    os << "footprint has zero area (all points collinear)";
    return fail();
  }
  return true;
}

bool parse_footprint(const std::string& text, Polygon* out, std::string* error) {
  // Grammar: '[' ( '[' num ',' num ']' ( ',' '[' num ',' num ']' )* )? ']'
  std::size_t pos = 0;
  const std::string& s = text;
  auto skip = [&]() { while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos]))) ++pos; };
  auto fail = [&](const std::string& what) {
    if (error)
      *error = "footprint \"" + text + "\" column " + std::to_string(pos + 1) + ": " + what +
               "; write [[x0, y0], [x1, y1], [x2, y2], ...] in metres";
    return false;
  };
  auto expect = [&](char c) {
    skip();
    if (pos >= s.size() || s[pos] != c) return false;
    ++pos;
    return true;
  };
  auto number = [&](double* v) {
    skip();
    const char* b = s.c_str() + pos;
    char* e = nullptr;
    *v = std::strtod(b, &e);
    if (e == b) return false;
    pos += static_cast<std::size_t>(e - b);
    return true;
  };
  Polygon p;
  if (!expect('[')) return fail("expected '['");
  skip();
  if (pos < s.size() && s[pos] == ']') {
    ++pos;
  } else {
    while (true) {
      Point2 q;
      if (!expect('[')) return fail("expected '[' opening a point");
      if (!number(&q.x)) return fail("expected a number (x)");
      if (!expect(',')) return fail("expected ',' between x and y");
      if (!number(&q.y)) return fail("expected a number (y)");
      if (!expect(']')) return fail("expected ']' closing a point (points have 2 coordinates)");
      p.push_back(q);
      skip();
      if (pos < s.size() && s[pos] == ',') {
        ++pos;
        continue;
      }
      if (!expect(']')) return fail("expected ',' or ']'");
      break;
    }
  }
  skip();
  if (pos != s.size()) return fail("unexpected text after the closing ']'");
  if (!validate_footprint(p, error)) return false;
  *out = std::move(p);
  return true;
}

void footprint_radii(const Polygon& fp, double* inscribed, double* circumscribed) {
  double mn = std::numeric_limits<double>::max(), mx = 0.0;
  const std::size_t n = fp.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double v = std::hypot(fp[i].x, fp[i].y);
    mn = std::min(mn, v);
    mx = std::max(mx, v);
    const double e = distance_to_segment(0.0, 0.0, fp[i], fp[(i + 1) % n]);
    mn = std::min(mn, e);
    mx = std::max(mx, e);
  }
  if (n == 0) mn = 0.0;
  *inscribed = mn;
  *circumscribed = mx;
}

void transform_footprint(const Polygon& fp, double x, double y, double yaw, Polygon* out) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  out->resize(fp.size());
  for (std::size_t i = 0; i < fp.size(); ++i)
    (*out)[i] = {x + c * fp[i].x - s * fp[i].y, y + s * fp[i].x + c * fp[i].y};
}

std::uint8_t footprint_cost(const Costmap2D& map, const Polygon& world) {
  const std::size_t n = world.size();
  if (n == 0) return FREE_SPACE;
  int x0, y0;
  if (!map.world_to_map(world[0].x, world[0].y, &x0, &y0)) return LETHAL_OBSTACLE;
  std::uint8_t best = FREE_SPACE;
  auto visit = [&](int x, int y) {
    const std::uint8_t c = map.at(x, y);
    if (c == LETHAL_OBSTACLE) {
      best = c;
      return false;
    }
    best = std::max(best, c);
    return true;
  };
  int px = x0, py = y0;
  for (std::size_t i = 1; i <= n; ++i) {
    int x1, y1;
    if (i < n) {
      if (!map.world_to_map(world[i].x, world[i].y, &x1, &y1)) return LETHAL_OBSTACLE;
    } else {
      x1 = x0;
      y1 = y0;
    }
    if (!for_each_line_cell(px, py, x1, y1, visit)) return LETHAL_OBSTACLE;
    px = x1;
    py = y1;
  }
  return best;
}

std::uint8_t footprint_cost_at(const Costmap2D& map, const Polygon& fp, double x, double y, double yaw,
                               Polygon* scratch) {
  transform_footprint(fp, x, y, yaw, scratch);
  return footprint_cost(map, *scratch);
}

std::uint8_t circle_cost(const Costmap2D& map, double x, double y, double radius) {
  int cx, cy;
  if (!map.world_to_map(x, y, &cx, &cy)) return LETHAL_OBSTACLE;
  std::uint8_t best = map.at(cx, cy);
  if (!(radius > 0.0)) return best;
  const double res = map.resolution();
  const int r = static_cast<int>(std::ceil(radius / res)) + 1;
  const double r2 = radius * radius;
  for (int iy = cy - r; iy <= cy + r; ++iy) {
    for (int ix = cx - r; ix <= cx + r; ++ix) {
      double wx, wy;
      map.map_to_world(ix, iy, &wx, &wy);
      if ((wx - x) * (wx - x) + (wy - y) * (wy - y) > r2) continue;
      const std::uint8_t c = map.at(ix, iy);
      if (c == LETHAL_OBSTACLE) return c;
      best = std::max(best, c);
    }
  }
  return best;
}

}  // namespace costmap2d
}  // namespace mppi
