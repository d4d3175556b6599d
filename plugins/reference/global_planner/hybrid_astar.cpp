// Hybrid-A* for car-like robots (hybrid_astar.hpp).
#include "hybrid_astar.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "mppi/costmap2d/cost_values.hpp"

namespace mppi::plugins {

using namespace costmap2d;

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

double wrap(double a) { return std::remainder(a, kTwoPi); }

}  // namespace

bool HybridAStar::blocked(const Costmap2D& map, double x, double y, double* cost) const {
  int ix, iy;
  if (!map.world_to_map(x, y, &ix, &iy)) return true;
  const int v = map.at(ix, iy);
  if (v == NO_INFORMATION) {
    if (p_.unknown_blocks) return true;
    *cost = std::max(*cost, 0.0);
    return false;
  }
  if (v >= p_.lethal_cost &&
      !(escape_ && v < LETHAL_OBSTACLE && std::hypot(x - sx_, y - sy_) <= p_.escape_radius))
    return true;
  *cost = std::max(*cost, static_cast<double>(v));
  return false;
}

void HybridAStar::grid_heuristic(const Costmap2D& map, int gix, int giy) {
  const int nx = map.nx(), ny = map.ny();
  const std::size_t n = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  h2d_.assign(n, std::numeric_limits<float>::infinity());
  dheap_.clear();
  const double res = map.resolution();
  const auto free_cost = [&](int ix, int iy, double* c) {
    const int v = map.at(ix, iy);
    if (v == NO_INFORMATION) {
      *c = 0.0;
      return !p_.unknown_blocks;
    }
    *c = v;
    if (v < p_.lethal_cost) return true;
    if (!escape_ || v >= LETHAL_OBSTACLE) return false;
    double wx, wy;
    map.map_to_world(ix, iy, &wx, &wy);
    return std::hypot(wx - sx_, wy - sy_) <= p_.escape_radius;
  };
  const std::size_t g = static_cast<std::size_t>(giy) * nx + gix;
  h2d_[g] = 0.f;
  dheap_.push_back({0.f, static_cast<std::uint32_t>(g)});
  const auto cmp = [](const std::pair<float, std::uint32_t>& a, const std::pair<float, std::uint32_t>& b) {
    return a.first > b.first;
  };
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!dheap_.empty()) {
    std::pop_heap(dheap_.begin(), dheap_.end(), cmp);
    const auto [d, i] = dheap_.back();
    dheap_.pop_back();
    if (d > h2d_[i]) continue;
    const int ix = static_cast<int>(i % nx), iy = static_cast<int>(i / nx);
    for (int k = 0; k < 8; ++k) {
      const int jx = ix + kDx[k], jy = iy + kDy[k];
      if (jx < 0 || jy < 0 || jx >= nx || jy >= ny) continue;
      double c;
      if (!free_cost(jx, jy, &c)) continue;
      const double len = (k < 4 ? 1.0 : M_SQRT2) * res;
      const float nd = d + static_cast<float>(len * (1.0 + p_.cost_penalty * c / 252.0));
      const std::size_t j = static_cast<std::size_t>(jy) * nx + jx;
      if (nd < h2d_[j]) {
        h2d_[j] = nd;
        dheap_.push_back({nd, static_cast<std::uint32_t>(j)});
        std::push_heap(dheap_.begin(), dheap_.end(), cmp);
      }
    }
  }
}

bool HybridAStar::plan(const Costmap2D& map, double sx, double sy, double syaw, double gx, double gy, double gyaw,
                       bool goal_has_yaw, std::vector<HybridPose>* path, std::string* why) {
  expansions_ = 0;
  const int nx = map.nx(), ny = map.ny(), nb = std::max(p_.heading_bins, 4);
  const double res = map.resolution(), R = p_.min_turning_radius, bin = kTwoPi / nb;
  // One primitive: the shortest arc of whole heading bins whose chord is at least sqrt(2) cells.
  const double chord = M_SQRT2 * res;
  const double turn = chord < 2.0 * R ? 2.0 * std::asin(chord / (2.0 * R)) : M_PI / 2.0;
  const double dtheta = std::max(1.0, std::ceil(turn / bin - 1e-9)) * bin;
  step_ = R * dtheta;
  const int samples = std::max(2, static_cast<int>(std::ceil(step_ / (0.5 * res))));

  int six, siy, gix, giy;
  if (!map.world_to_map(sx, sy, &six, &siy)) {
    if (why) *why = fmt::format("the start ({:.2f}, {:.2f}) is off the map", sx, sy);
    return false;
  }
  if (!map.world_to_map(gx, gy, &gix, &giy)) {
    if (why) *why = fmt::format("the goal ({:.2f}, {:.2f}) is off the map", gx, gy);
    return false;
  }
  double c0 = 0.0;
  escape_ = false;
  sx_ = sx;
  sy_ = sy;
  if (blocked(map, gx, gy, &c0)) {
    if (why) *why = "the goal lies in an obstacle or its inscribed zone";
    return false;
  }
  escape_ = blocked(map, sx, sy, &c0);
  grid_heuristic(map, gix, giy);
  if (!std::isfinite(h2d_[static_cast<std::size_t>(siy) * nx + six])) {
    if (why) *why = "no grid path joins the start and the goal";
    return false;
  }

  const std::size_t count = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * nb;
  if (nodes_.size() != count) {
    nodes_.assign(count, Node{0, 0, 0, 0, -1, 0, 0, 0});
    touched_.clear();
  } else {
    for (std::uint32_t i : touched_) nodes_[i].state = 0;
    touched_.clear();
  }
  heap_.clear();
  const auto index_of = [&](double x, double y, double yaw, std::uint32_t* out) {
    int ix, iy;
    if (!map.world_to_map(x, y, &ix, &iy)) return false;
    double a = std::fmod(yaw, kTwoPi);
    if (a < 0) a += kTwoPi;
    const int b = std::min(static_cast<int>(a / bin), nb - 1);
    *out = static_cast<std::uint32_t>((static_cast<std::size_t>(iy) * nx + ix) * nb + b);
    return true;
  };
  const auto h = [&](double x, double y) {
    int ix, iy;
    map.world_to_map_unbounded(x, y, &ix, &iy);
    ix = std::clamp(ix, 0, nx - 1);
    iy = std::clamp(iy, 0, ny - 1);
    const double grid = h2d_[static_cast<std::size_t>(iy) * nx + ix];
    return std::max(grid, std::hypot(gx - x, gy - y));
  };
  const auto cmp = [](const std::pair<double, std::uint32_t>& a, const std::pair<double, std::uint32_t>& b) {
    return a.first > b.first;
  };
  std::uint32_t si = 0;
  index_of(sx, sy, syaw, &si);
  nodes_[si] = Node{sx, sy, syaw, 0.0, -1, 1, 0, 1};
  touched_.push_back(si);
  heap_.push_back({h(sx, sy), si});

  const int ndir = p_.allow_reverse ? 2 : 1;
  std::int64_t goal_node = -1;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), cmp);
    const auto [f, i] = heap_.back();
    heap_.pop_back();
    Node& n = nodes_[i];
    if (n.state == 2 || f > n.g + h(n.x, n.y) + 1e-9) continue;
    n.state = 2;
    const Node cur = n;
    if (std::hypot(cur.x - gx, cur.y - gy) <= p_.goal_xy_tolerance &&
        (!goal_has_yaw || std::abs(wrap(cur.yaw - gyaw)) <= p_.goal_yaw_tolerance)) {
      goal_node = i;
      break;
    }
    if (++expansions_ > p_.max_expansions) break;
    for (int di = 0; di < ndir; ++di) {
      const int dir = di == 0 ? 1 : -1;
      for (int s = -1; s <= 1; ++s) {
        const double kappa = s / R, ds = dir * step_;
        double cost = 0.0, x1 = cur.x, y1 = cur.y, th1 = cur.yaw;
        bool hit = false;
        for (int k = 1; k <= samples && !hit; ++k) {
          const double l = ds * k / samples;
          if (s == 0) {
            x1 = cur.x + l * std::cos(cur.yaw);
            y1 = cur.y + l * std::sin(cur.yaw);
            th1 = cur.yaw;
          } else {
            th1 = cur.yaw + kappa * l;
            x1 = cur.x + (std::sin(th1) - std::sin(cur.yaw)) / kappa;
            y1 = cur.y - (std::cos(th1) - std::cos(cur.yaw)) / kappa;
          }
          hit = blocked(map, x1, y1, &cost);
        }
        if (hit) continue;
        std::uint32_t j;
        if (!index_of(x1, y1, th1, &j) || j == i) continue;
        double w = step_ * (1.0 + p_.cost_penalty * cost / 252.0);
        if (s != 0) w *= p_.non_straight_penalty;
        if (dir < 0) w *= p_.reverse_penalty;
        if (cur.parent >= 0 && cur.dir != dir) w += p_.change_penalty;
        const double g = cur.g + w;
        Node& m = nodes_[j];
        if (m.state == 0) {
          touched_.push_back(j);
        } else if (m.state == 2 || g >= m.g) {
          continue;
        }
        m = Node{x1, y1, wrap(th1), g, static_cast<int>(i), static_cast<std::int8_t>(dir), static_cast<std::int8_t>(s), 1};
        heap_.push_back({g + h(x1, y1), j});
        std::push_heap(heap_.begin(), heap_.end(), cmp);
      }
    }
  }
  if (goal_node < 0) {
    if (why) {
      if (expansions_ > p_.max_expansions)
        *why = fmt::format("hybrid A* ran out of its {} expansions", p_.max_expansions);
      else
        *why = "hybrid A* searched every pose it may reach (the turning radius or the reverse rules "
               "leave no way)";
    }
    return false;
  }
  // The primitives from the start to the goal node, each in `sub` poses.
  path->clear();
  int moves = 0;
  for (std::int64_t i = goal_node; nodes_[static_cast<std::size_t>(i)].parent >= 0;
       i = nodes_[static_cast<std::size_t>(i)].parent)
    ++moves;
  const int sub = std::max(1, static_cast<int>(std::lround(step_ / res)));
  path->resize(static_cast<std::size_t>(moves) * sub + 1);
  std::size_t at = path->size() - 1;
  for (std::int64_t i = goal_node; nodes_[static_cast<std::size_t>(i)].parent >= 0;
       i = nodes_[static_cast<std::size_t>(i)].parent) {
    const Node& n = nodes_[static_cast<std::size_t>(i)];
    const Node& p = nodes_[static_cast<std::size_t>(n.parent)];
    const double kappa = n.steer / R;
    for (int k = sub; k >= 1; --k, --at) {
      const double l = n.dir * step_ * k / sub;
      HybridPose& q = (*path)[at];
      if (n.steer == 0) {
        q.x = p.x + l * std::cos(p.yaw);
        q.y = p.y + l * std::sin(p.yaw);
        q.yaw = p.yaw;
      } else {
        q.yaw = p.yaw + kappa * l;
        q.x = p.x + (std::sin(q.yaw) - std::sin(p.yaw)) / kappa;
        q.y = p.y - (std::cos(q.yaw) - std::cos(p.yaw)) / kappa;
      }
      q.yaw = wrap(q.yaw);
      q.direction = n.dir;
    }
  }
  (*path)[0] = {sx, sy, wrap(syaw), path->size() >= 2 ? (*path)[1].direction : 1};
  HybridPose& end = path->back();
  end.x = gx;
  end.y = gy;
  if (goal_has_yaw) end.yaw = wrap(gyaw);
  return true;
}

}  // namespace mppi::plugins
