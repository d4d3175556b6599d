// Seeded random forests (mppi/ground_world/forest.hpp).
#include "mppi/ground_world/forest.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mppi/philox.hpp"

namespace mppi {
namespace ground_world {

namespace {

constexpr std::uint32_t kForestStream = 0x464F5245u;  // "FORE"
constexpr double kMaxTrees = 1e6;

std::string num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

double uniform53(std::uint32_t a, std::uint32_t b) {
  return (static_cast<double>(a >> 5) * 67108864.0 + static_cast<double>(b >> 6)) *
         (1.0 / 9007199254740992.0);
}

}  // namespace

double forest_uniform(std::uint64_t seed, std::uint64_t index, int slot) {
  const std::uint32_t ctr[4] = {static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32),
                                kForestStream, slot == 2 ? 1u : 0u};
  std::uint32_t key[2];
  philox::make_key(seed, key);
  std::uint32_t r[4];
  philox::philox4x32_10(ctr, key, r);
  return slot == 1 ? uniform53(r[2], r[3]) : uniform53(r[0], r[1]);
}

bool ForestParams::validate(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  std::string why;
  if (!area.is_valid(&why)) return fail("forest area: " + why + "; give min < max in x and y");
  if (!std::isfinite(density) || density < 0.0)
    return fail("forest density: must be a finite number >= 0 [trees/m^2], got " + num(density) +
                "; e.g. 0.1 or 0.2");
  if (!std::isfinite(r_min) || !(r_min > 0.0))
    return fail("forest r_min: must be > 0 [m], got " + num(r_min) + "; e.g. 0.25");
  if (!std::isfinite(r_max) || r_max < r_min)
    return fail("forest r_max: must be >= r_min (" + num(r_min) + ") [m], got " + num(r_max) +
                "; raise r_max or lower r_min");
  if (!std::isfinite(min_gap) || min_gap < 0.0)
    return fail("forest min_gap: must be >= 0 [m], got " + num(min_gap) + "; use 0 for no gap");
  for (std::size_t i = 0; i < keep_out.size(); ++i) {
    const KeepOut& k = keep_out[i];
    if (!std::isfinite(k.center.x) || !std::isfinite(k.center.y) || !std::isfinite(k.radius) ||
        k.radius < 0.0)
      return fail("forest keep_out[" + std::to_string(i) +
                  "]: centre must be finite and radius >= 0 [m]; e.g. {center: [0, 0], radius: 2}");
  }
  if (max_candidates_per_tree < 1)
    return fail("forest max_candidates_per_tree: must be >= 1, got " + std::to_string(max_candidates_per_tree));
  const double n = std::round(density * area.width() * area.height());
  if (!(n <= kMaxTrees))
    return fail("forest: density * area asks for " + num(n) + " trees, at most 1e6 are supported; "
                "lower the density or the area");
  return true;
}

bool generate_forest(const ForestParams& p, Forest* out, std::string* error) {
  if (!p.validate(error)) return false;
  Forest f;
  f.requested = static_cast<std::size_t>(std::round(p.density * p.area.width() * p.area.height()));
  f.trees.reserve(f.requested);
  // Bucket grid over the area: a candidate only needs the trees of its own
  // and the eight neighbouring buckets (bucket edge >= the largest reach).
  double cell = 2.0 * p.r_max + p.min_gap;
  const double w = p.area.width(), h = p.area.height();
  while ((w / cell) * (h / cell) > 4e6) cell *= 2.0;
  const int nx = std::max(1, static_cast<int>(std::ceil(w / cell)));
  const int ny = std::max(1, static_cast<int>(std::ceil(h / cell)));
  std::vector<int> head(static_cast<std::size_t>(nx) * ny, -1), next;
  next.reserve(f.requested);
  auto bucket = [&](double v, double lo, int n) {
    return std::min(n - 1, std::max(0, static_cast<int>((v - lo) / cell)));
  };
  const std::uint64_t budget = static_cast<std::uint64_t>(p.max_candidates_per_tree) * f.requested;
  std::uint64_t i = 0;
  for (; f.trees.size() < f.requested && i < budget; ++i) {
    const Circle c{{p.area.min_x + forest_uniform(p.seed, i, 0) * w, p.area.min_y + forest_uniform(p.seed, i, 1) * h},
                   p.r_min + forest_uniform(p.seed, i, 2) * (p.r_max - p.r_min)};
    bool ok = true;
    for (const auto& k : p.keep_out) {
      if (std::hypot(c.center.x - k.center.x, c.center.y - k.center.y) < k.radius + c.radius) {
        ok = false;
        break;
      }
    }
    const int bx = bucket(c.center.x, p.area.min_x, nx), by = bucket(c.center.y, p.area.min_y, ny);
    for (int y = std::max(0, by - 1); ok && y <= std::min(ny - 1, by + 1); ++y) {
      for (int x = std::max(0, bx - 1); ok && x <= std::min(nx - 1, bx + 1); ++x) {
        for (int t = head[static_cast<std::size_t>(y) * nx + x]; t >= 0; t = next[static_cast<std::size_t>(t)]) {
          const Circle& o = f.trees[static_cast<std::size_t>(t)];
          if (std::hypot(c.center.x - o.center.x, c.center.y - o.center.y) < c.radius + o.radius + p.min_gap) {
            ok = false;
            break;
          }
        }
      }
    }
    if (!ok) continue;
    const std::size_t b = static_cast<std::size_t>(by) * nx + bx;
    next.push_back(head[b]);
    head[b] = static_cast<int>(f.trees.size());
    f.trees.push_back(c);
  }
  f.candidates = static_cast<std::size_t>(i);
  if (f.trees.size() < f.requested) {
    if (error)
      *error = "forest: placed " + std::to_string(f.trees.size()) + " of " + std::to_string(f.requested) +
               " trees in " + std::to_string(f.candidates) +
               " candidates; lower the density, min_gap, r_max or the keep-out radii";
    return false;
  }
  *out = std::move(f);
  return true;
}

int add_forest(const Forest& forest, World2D* world) {
  int first = World2D::kNone;
  for (const auto& t : forest.trees) {
    const int id = world->add_circle(t, nullptr);
    if (first == World2D::kNone) first = id;
  }
  world->build_index();
  return first;
}

}  // namespace ground_world
}  // namespace mppi
