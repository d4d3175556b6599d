// YAML obstacle files (mppi/ground_world/obstacle_file.hpp).
#include "mppi/ground_world/obstacle_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/ground_world/forest.hpp"

namespace mppi {
namespace ground_world {

namespace {

struct FileError {
  std::string message;
};

class Reader {
 public:
  explicit Reader(std::string name) : name_(std::move(name)) {}

  std::string at(const YAML::Mark& m) const {
    if (m.line < 0) return name_;
    return name_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& msg) const {
    throw FileError{at(n.Mark()) + ": " + msg};
  }

  /// The map's keys must be unique and among `allowed`.
  void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, const std::string& what) const {
    if (!map.IsMap()) fail(map, what + " must be a mapping {key: value, ...}; valid keys: " + join(allowed));
    std::map<std::string, int> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node k = it->first;
      if (!k.IsScalar()) fail(k, what + ": keys must be plain words; valid keys: " + join(allowed));
      const std::string key = k.Scalar();
      bool known = false;
      for (const auto& a : allowed) known = known || a == key;
      if (!known) {
        const std::string near = nearest_match(key, allowed);
        fail(k, "unknown key '" + key + "' in " + what +
                    (near.empty() ? "; valid keys: " + join(allowed) : "; did you mean '" + near + "'?"));
      }
      auto s = seen.find(key);
      if (s != seen.end())
        fail(k, "duplicate key '" + key + "' in " + what + " (first at line " + std::to_string(s->second) +
                    "); keep one of them");
      seen[key] = k.Mark().line + 1;
    }
  }

  YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& what,
                      const std::string& example) const {
    const YAML::Node& cmap = map;
    YAML::Node v = cmap[key];
    if (!v) fail(map, what + " has no '" + key + "'; add " + key + ": " + example);
    return v;
  }

  double number(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, what + " must be a number, got '" + n.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail(n, what + " must be a finite number, got '" + n.Scalar() + "'");
    return v;
  }

  Vec2 vec2(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 2) fail(n, what + " must be a pair [x, y] of numbers in metres");
    return {number(n[0], what + " x"), number(n[1], what + " y")};
  }

  std::uint64_t count(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a whole number >= 0");
    const std::string& s = n.Scalar();
    bool digits = !s.empty() && s.size() <= 20;
    for (char c : s) digits = digits && c >= '0' && c <= '9';
    if (digits) {
      try {
        return std::stoull(s);
      } catch (const std::exception&) {
      }
    }
    fail(n, what + " must be a whole number in [0, 2^64), got '" + s + "'");
  }

  /// A list; an empty value (`circles:`) is an empty list.
  YAML::Node sequence(const YAML::Node& n, const std::string& what) const {
    if (n.IsNull()) return YAML::Node(YAML::NodeType::Sequence);
    if (!n.IsSequence()) fail(n, what + " must be a list (- item or [a, b])");
    return n;
  }

 private:
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  }
  std::string name_;
};

Rect read_rect(const Reader& r, const YAML::Node& n, const std::string& what, bool with_outside, Outside* outside) {
  std::vector<std::string> keys = {"min", "max"};
  if (with_outside) keys.push_back("outside");
  r.check_keys(n, keys, what);
  const Vec2 lo = r.vec2(r.required(n, "min", what, "[x, y]"), what + " min");
  const YAML::Node hi_node = r.required(n, "max", what, "[x, y]");
  const Vec2 hi = r.vec2(hi_node, what + " max");
  const Rect rect{lo.x, lo.y, hi.x, hi.y};
  std::string why;
  if (!rect.is_valid(&why)) r.fail(hi_node, what + ": " + why + "; make max greater than min");
  if (with_outside) {
    const YAML::Node& cn = n;
    const YAML::Node o = cn["outside"];
    *outside = Outside::kFree;
    if (o) {
      const std::string s = o.IsScalar() ? o.Scalar() : "";
      if (s == "wall") {
        *outside = Outside::kWall;
      } else if (s != "free") {
        const std::string near = nearest_match(s, {"free", "wall"});
        r.fail(o, "bounds outside must be 'free' or 'wall', got '" + s + "'" +
                      (near.empty() ? "" : "; did you mean '" + near + "'?"));
      }
    }
  }
  return rect;
}

void read_forest(const Reader& r, const YAML::Node& n, World2D* w) {
  const std::string what = "a forest";
  r.check_keys(n, {"area", "density", "radius", "min_gap", "seed", "keep_out", "max_candidates_per_tree"}, what);
  ForestParams p;
  p.area = read_rect(r, r.required(n, "area", what, "{min: [x, y], max: [x, y]}"), "forest area", false, nullptr);
  const YAML::Node dn = r.required(n, "density", what, "0.1");
  p.density = r.number(dn, "forest density");
  if (p.density < 0.0) r.fail(dn, "forest density must be >= 0 [trees/m^2]; e.g. 0.1");
  const YAML::Node& cn = n;
  if (const YAML::Node rn = cn["radius"]) {
    if (rn.IsSequence() && rn.size() == 2) {
      p.r_min = r.number(rn[0], "forest radius min");
      p.r_max = r.number(rn[1], "forest radius max");
    } else {
      p.r_min = p.r_max = r.number(rn, "forest radius");
    }
    if (!(p.r_min > 0.0)) r.fail(rn, "forest radius must be > 0 [m]; e.g. [0.25, 0.5]");
    if (p.r_max < p.r_min) r.fail(rn, "forest radius range must be [min, max] with min <= max");
  }
  if (const YAML::Node g = cn["min_gap"]) {
    p.min_gap = r.number(g, "forest min_gap");
    if (p.min_gap < 0.0) r.fail(g, "forest min_gap must be >= 0 [m]; use 0 for no gap");
  }
  if (const YAML::Node s = cn["seed"]) p.seed = r.count(s, "forest seed");
  if (const YAML::Node m = cn["max_candidates_per_tree"]) {
    const std::uint64_t v = r.count(m, "forest max_candidates_per_tree");
    if (v < 1 || v > 1000000) r.fail(m, "forest max_candidates_per_tree must be in [1, 1000000]");
    p.max_candidates_per_tree = static_cast<int>(v);
  }
  if (const YAML::Node k = cn["keep_out"]) {
    for (const auto& item : r.sequence(k, "forest keep_out")) {
      r.check_keys(item, {"center", "radius"}, "a keep_out disc");
      KeepOut ko;
      ko.center = r.vec2(r.required(item, "center", "a keep_out disc", "[x, y]"), "keep_out center");
      const YAML::Node rn = r.required(item, "radius", "a keep_out disc", "2.0");
      ko.radius = r.number(rn, "keep_out radius");
      if (ko.radius < 0.0) r.fail(rn, "keep_out radius must be >= 0 [m]");
      p.keep_out.push_back(ko);
    }
  }
  Forest f;
  std::string err;
  if (!generate_forest(p, &f, &err)) r.fail(n, err);
  add_forest(f, w);
}

World2D read_world(const Reader& r, const YAML::Node& root) {
  World2D w;
  if (root.IsNull()) return w;
  r.check_keys(root, {"bounds", "circles", "boxes", "polygons", "forests"}, "the obstacle file");
  const YAML::Node& c = root;
  if (const YAML::Node b = c["bounds"]) {
    Outside outside = Outside::kFree;
    const Rect rect = read_rect(r, b, "bounds", true, &outside);
    w.set_bounds(rect, outside, nullptr);
  }
  std::string err;
  if (const YAML::Node list = c["circles"]) {
    for (const auto& item : r.sequence(list, "circles")) {
      r.check_keys(item, {"center", "radius"}, "a circle");
      Circle ci;
      ci.center = r.vec2(r.required(item, "center", "a circle", "[x, y]"), "circle center");
      const YAML::Node rn = r.required(item, "radius", "a circle", "0.5");
      ci.radius = r.number(rn, "circle radius");
      if (!(ci.radius > 0.0))
        r.fail(rn, "circle radius must be > 0 [m], got " + rn.Scalar() + "; give the radius in metres");
      if (w.add_circle(ci, &err) < 0) r.fail(item, err);
    }
  }
  if (const YAML::Node list = c["boxes"]) {
    for (const auto& item : r.sequence(list, "boxes")) {
      r.check_keys(item, {"center", "size", "yaw"}, "a box");
      Box bx;
      bx.center = r.vec2(r.required(item, "center", "a box", "[x, y]"), "box center");
      const YAML::Node sn = r.required(item, "size", "a box", "[length, width]");
      bx.size = r.vec2(sn, "box size");
      if (!(bx.size.x > 0.0) || !(bx.size.y > 0.0))
        r.fail(sn, "box size must be > 0 [m] on both sides; give [length, width]");
      const YAML::Node& ci = item;
      if (const YAML::Node y = ci["yaw"]) bx.yaw = r.number(y, "box yaw");
      if (w.add_box(bx, &err) < 0) r.fail(item, err);
    }
  }
  if (const YAML::Node list = c["polygons"]) {
    for (const auto& item : r.sequence(list, "polygons")) {
      r.check_keys(item, {"points"}, "a polygon");
      const YAML::Node pn = r.required(item, "points", "a polygon", "[[x0, y0], [x1, y1], [x2, y2]]");
      std::vector<Vec2> pts;
      for (const auto& p : r.sequence(pn, "polygon points")) pts.push_back(r.vec2(p, "polygon point"));
      // A closing point equal to the first is accepted and dropped.
      if (pts.size() > 3 && pts.front().x == pts.back().x && pts.front().y == pts.back().y) pts.pop_back();
      if (pts.size() < 3)
        r.fail(pn, "a polygon needs at least 3 points, got " + std::to_string(pts.size()) +
                       "; list its corners in order");
      std::string why;
      if (!polygon_is_simple(pts.data(), pts.size(), &why))
        r.fail(pn, "polygon is not simple: " + why +
                       " (edge i joins point i to i+1); list the corners in order around the outline");
      if (w.add_polygon(pts, &err) < 0) r.fail(item, err);
    }
  }
  if (const YAML::Node list = c["forests"]) {
    for (const auto& item : r.sequence(list, "forests")) read_forest(r, item, &w);
  }
  w.build_index();
  return w;
}

}  // namespace

bool parse_obstacle_file(const std::string& text, const std::string& name, World2D* out, std::string* error) {
  const Reader r(name);
  try {
    const YAML::Node root = YAML::Load(text);
    *out = read_world(r, root);
    return true;
  } catch (const FileError& e) {
    if (error) *error = e.message;
  } catch (const YAML::Exception& e) {
    if (error) *error = r.at(e.mark) + ": " + e.msg + "; fix the YAML syntax";
  }
  return false;
}

bool load_obstacle_file(const std::string& path, World2D* out, std::string* error) {
  std::ifstream f(path);
  if (!f) {
    if (error) *error = path + ": cannot open the obstacle file; check the path";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_obstacle_file(ss.str(), path, out, error);
}

}  // namespace ground_world
}  // namespace mppi
