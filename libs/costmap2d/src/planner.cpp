// planner.cpp - A* and Theta* on the costmap grid.
#include "mppi/costmap2d/planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace mppi {
namespace costmap2d {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

// Visits the cells a straight segment between two cell centres touches
// (supercover: both side cells when it passes exactly through a corner).
// f(ix, iy) returns false to stop; returns false if stopped.
template <class F>
bool for_each_supercover_cell(int x0, int y0, int x1, int y1, F&& f) {
  const int nx = std::abs(x1 - x0), ny = std::abs(y1 - y0);
  const int sx = x1 >= x0 ? 1 : -1, sy = y1 >= y0 ? 1 : -1;
  int x = x0, y = y0;
  if (!f(x, y)) return false;
  long ix = 0, iy = 0;
  while (ix < nx || iy < ny) {
    if (ix == nx) {
      y += sy;
      ++iy;
    } else if (iy == ny) {
      x += sx;
      ++ix;
    } else {
      // Crossing of the next vertical vs the next horizontal cell border.
      const long d = (1 + 2 * ix) * static_cast<long>(ny) - (1 + 2 * iy) * static_cast<long>(nx);
      if (d == 0) {
        if (!f(x + sx, y) || !f(x, y + sy)) return false;
        x += sx;
        y += sy;
        ++ix;
        ++iy;
      } else if (d < 0) {
        x += sx;
        ++ix;
      } else {
        y += sy;
        ++iy;
      }
    }
    if (!f(x, y)) return false;
  }
  return true;
}

}  // namespace

bool parse_planner_algorithm(const std::string& w, PlannerAlgorithm* out) {
  if (w == "astar") *out = PlannerAlgorithm::kAStar;
  else if (w == "theta_star") *out = PlannerAlgorithm::kThetaStar;
  else return false;
  return true;
}

bool parse_unknown_space(const std::string& w, UnknownSpace* out) {
  if (w == "free") *out = UnknownSpace::kFree;
  else if (w == "costly") *out = UnknownSpace::kCostly;
  else if (w == "forbidden") *out = UnknownSpace::kForbidden;
  else return false;
  return true;
}

bool PlannerParams::validate(std::string* error) const {
  std::ostringstream os;
  if (!(std::isfinite(cost_penalty) && cost_penalty >= 0.0)) {
    os << "planner cost_penalty " << cost_penalty << ": must be finite and >= 0";
  } else if (lethal_cost < 1 || lethal_cost > 254) {
    os << "planner lethal_cost " << lethal_cost
       << ": must be in [1, 254] (253: avoid the inscribed zone, 254: only lethal cells)";
  } else if (unknown_cost < 0 || unknown_cost > 252) {
    os << "planner unknown_cost " << unknown_cost << ": must be in [0, 252]";
  } else if (max_expansions < 0) {
    os << "planner max_expansions " << max_expansions << ": must be >= 0 (0: no limit)";
  } else {
    return true;
  }
  if (error) *error = os.str();
  return false;
}

GridPlanner::GridPlanner(const PlannerParams& p) { set_params(p); }

void GridPlanner::set_params(const PlannerParams& p) {
  std::string err;
  if (!p.validate(&err)) throw std::invalid_argument(err);
  p_ = p;
  for (int v = 0; v < 256; ++v) {
    float c;
    if (v == NO_INFORMATION) {
      c = p.unknown == UnknownSpace::kFree     ? 0.f
          : p.unknown == UnknownSpace::kCostly ? static_cast<float>(p.unknown_cost)
                                               : -1.f;
    } else {
      c = v >= p.lethal_cost ? -1.f : static_cast<float>(v);
    }
    lut_[v] = c;
  }
}

void GridPlanner::resize(std::size_t n) {
  if (nodes_.size() == n) return;
  nodes_.assign(n, Node{0.0, -1, -1, 0u, 0u});
  heap_.clear();
  heap_.reserve(n);
  cells_.reserve(1024);
  generation_ = 0;
}

double GridPlanner::segment_cost(const Costmap2D& map, int a, int b) const {
  const int nx = map.nx();
  const int x0 = a % nx, y0 = a / nx, x1 = b % nx, y1 = b / nx;
  const std::uint8_t* cells = map.data();
  double sum = 0.0;
  int count = 0;
  const bool ok = for_each_supercover_cell(x0, y0, x1, y1, [&](int x, int y) {
    const float c = lut_[cells[static_cast<std::size_t>(y) * nx + x]];
    if (c < 0.f) return false;
    sum += c;
    ++count;
    return true;
  });
  if (!ok) return -1.0;
  const double len = std::hypot(double(x1 - x0), double(y1 - y0)) * map.resolution();
  return len * (1.0 + p_.cost_penalty * (sum / count) / MAX_NON_OBSTACLE);
}

double GridPlanner::heuristic(int a, int goal, int nx) const {
  const double dx = std::abs(a % nx - goal % nx), dy = std::abs(a / nx - goal / nx);
  if (p_.algorithm == PlannerAlgorithm::kAStar)
    return (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy)) * res_;
  return std::hypot(dx, dy) * res_;
}

void GridPlanner::sift_up(std::size_t i) {
  const HeapEntry e = heap_[i];
  while (i > 0) {
    const std::size_t parent = (i - 1) / 2;
    if (heap_[parent].f <= e.f) break;
    heap_[i] = heap_[parent];
    nodes_[heap_[i].node].heap_pos = static_cast<int>(i);
    i = parent;
  }
  heap_[i] = e;
  nodes_[e.node].heap_pos = static_cast<int>(i);
}

void GridPlanner::sift_down(std::size_t i) {
  const std::size_t n = heap_.size();
  const HeapEntry e = heap_[i];
  while (true) {
    std::size_t c = 2 * i + 1;
    if (c >= n) break;
    if (c + 1 < n && heap_[c + 1].f < heap_[c].f) ++c;
    if (e.f <= heap_[c].f) break;
    heap_[i] = heap_[c];
    nodes_[heap_[i].node].heap_pos = static_cast<int>(i);
    i = c;
  }
  heap_[i] = e;
  nodes_[e.node].heap_pos = static_cast<int>(i);
}

void GridPlanner::heap_push_or_decrease(int node, double f) {
  const int pos = nodes_[node].heap_pos;
  if (pos < 0) {
    heap_.push_back({f, node});
    sift_up(heap_.size() - 1);
  } else {
    heap_[static_cast<std::size_t>(pos)].f = f;  // f only decreases
    sift_up(static_cast<std::size_t>(pos));
  }
}

int GridPlanner::heap_pop() {
  const int top = heap_[0].node;
  nodes_[top].heap_pos = -1;
  const HeapEntry last = heap_.back();
  heap_.pop_back();
  if (!heap_.empty()) {
    heap_[0] = last;
    nodes_[last.node].heap_pos = 0;
    sift_down(0);
  }
  return top;
}

bool GridPlanner::plan(const Costmap2D& map, double sx, double sy, double gx, double gy,
                       std::vector<Pose2>* path, std::string* error) {
  path->clear();
  last_cost_ = 0.0;
  last_expansions_ = 0;
  cells_.clear();
  auto fail = [&](const std::string& msg) {
    if (error) *error = msg;
    return false;
  };
  auto pt = [](double x, double y) {
    std::ostringstream os;
    os << "(" << x << ", " << y << ")";
    return os.str();
  };
  if (map.cell_count() == 0) return fail("planner: the costmap is empty");
  const int nx = map.nx(), ny = map.ny();
  int six, siy, gix, giy;
  auto bounds = [&]() {
    std::ostringstream os;
    os << "[" << map.origin_x() << ", " << map.origin_x() + nx * map.resolution() << "] x ["
       << map.origin_y() << ", " << map.origin_y() + ny * map.resolution() << "] m";
    return os.str();
  };
  if (!map.world_to_map(sx, sy, &six, &siy))
    return fail("planner: start " + pt(sx, sy) + " is off the costmap " + bounds());
  if (!map.world_to_map(gx, gy, &gix, &giy))
    return fail("planner: goal " + pt(gx, gy) + " is off the costmap " + bounds());
  auto blocked_reason = [&](const char* what, double x, double y, int ix, int iy) {
    const int v = map.at(ix, iy);
    std::ostringstream os;
    os << "planner: " << what << " " << pt(x, y) << " is in ";
    if (v == NO_INFORMATION)
      os << "unknown space (cell (" << ix << ", " << iy
         << ") is 255) and unknown space is forbidden; set unknown_space to free or costly, or move the "
         << what;
    else
      os << (v == LETHAL_OBSTACLE ? "lethal" : "inscribed") << " space (cell (" << ix << ", " << iy
         << ") cost " << v << " >= lethal_cost " << p_.lethal_cost << "); move the " << what
         << " out of the obstacle";
    return os.str();
  };
  if (lut_[map.at(six, siy)] < 0.f) return fail(blocked_reason("start", sx, sy, six, siy));
  if (lut_[map.at(gix, giy)] < 0.f) return fail(blocked_reason("goal", gx, gy, gix, giy));

  resize(map.cell_count());
  res_ = map.resolution();
  if (++generation_ == 0) {
    for (Node& nd : nodes_) nd.stamp = 0u;
    generation_ = 1;
  }
  heap_.clear();
  const int start = static_cast<int>(map.index(six, siy));
  const int goal = static_cast<int>(map.index(gix, giy));
  auto touch = [&](int n) -> Node& {
    Node& nd = nodes_[n];
    if (nd.stamp != generation_) nd = Node{std::numeric_limits<double>::infinity(), -1, -1, generation_, 0u};
    return nd;
  };
  touch(start).g = 0.0;
  nodes_[start].parent = start;
  heap_push_or_decrease(start, heuristic(start, goal, nx));
  const std::size_t budget =
      p_.max_expansions > 0 ? static_cast<std::size_t>(p_.max_expansions) : map.cell_count();
  const bool theta = p_.algorithm == PlannerAlgorithm::kThetaStar;
  static const int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static const int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const std::uint8_t* cells = map.data();
  bool found = false;
  while (!heap_.empty()) {
    const int s = heap_pop();
    if (s == goal) {
      found = true;
      break;
    }
    nodes_[s].closed = 1;
    if (last_expansions_ >= budget) {
      std::ostringstream os;
      os << "planner: expansion budget of " << budget << " nodes exhausted before reaching the goal "
         << pt(gx, gy) << "; raise max_expansions or plan a shorter leg";
      return fail(os.str());
    }
    ++last_expansions_;
    const int x = s % nx, y = s / nx;
    const int ps = nodes_[s].parent;
    const double gs = nodes_[s].g;
    for (int k = 0; k < 8; ++k) {
      const int xn = x + kDx[k], yn = y + kDy[k];
      if (xn < 0 || yn < 0 || xn >= nx || yn >= ny) continue;
      const int n = yn * nx + xn;
      Node& nn = touch(n);
      if (nn.closed) continue;
      // Path 1: the move from s (its cells: s, n and, diagonally, the two
      // corner cells), the same arithmetic as segment_cost().
      const float cs = lut_[cells[s]], cn = lut_[cells[n]];
      if (cn < 0.f) continue;
      double sum = double(cs) + double(cn);
      double len = res_;
      int count = 2;
      if (k >= 4) {
        const float c1 = lut_[cells[y * nx + xn]], c2 = lut_[cells[yn * nx + x]];
        if (c1 < 0.f || c2 < 0.f) continue;
        sum = double(cs) + double(c1) + double(c2) + double(cn);
        count = 4;
        len = kSqrt2 * res_;
      }
      double g = gs + len * (1.0 + p_.cost_penalty * (sum / count) / MAX_NON_OBSTACLE);
      int parent = s;
      // Path 2 (Theta*): straight from s's parent, when it can beat the best
      // known cost (a move costs at least its length).
      if (theta && ps != s) {
        const double gp = nodes_[ps].g;
        const double lb = gp + std::hypot(double(xn - ps % nx), double(yn - ps / nx)) * res_;
        if (lb < std::min(g, nn.g)) {
          const double c = segment_cost(map, ps, n);
          if (c >= 0.0 && gp + c < g) {
            g = gp + c;
            parent = ps;
          }
        }
      }
      if (g < nn.g) {
        nn.g = g;
        nn.parent = parent;
        heap_push_or_decrease(n, g + heuristic(n, goal, nx));
      }
    }
  }
  if (!found) {
    std::ostringstream os;
    os << "planner: goal " << pt(gx, gy) << " is unreachable from the start " << pt(sx, sy)
       << ": every route crosses cells >= lethal_cost " << p_.lethal_cost
       << (p_.unknown == UnknownSpace::kForbidden ? " or unknown space" : "") << " (" << last_expansions_
       << " cells expanded)";
    return fail(os.str());
  }
  last_cost_ = nodes_[goal].g;
  for (int n = goal;; n = nodes_[n].parent) {
    cells_.push_back(n);
    if (n == start) break;
  }
  std::reverse(cells_.begin(), cells_.end());
  path->reserve(cells_.size() + 1);
  path->push_back({sx, sy, 0.0});
  for (std::size_t i = 1; i + 1 < cells_.size(); ++i) {
    Pose2 p;
    map.map_to_world(cells_[i] % nx, cells_[i] / nx, &p.x, &p.y);
    path->push_back(p);
  }
  path->push_back({gx, gy, 0.0});
  for (std::size_t i = 0; i + 1 < path->size(); ++i) {
    Pose2& a = (*path)[i];
    const Pose2& b = (*path)[i + 1];
    a.yaw = std::atan2(b.y - a.y, b.x - a.x);
  }
  if (path->size() >= 2) path->back().yaw = (*path)[path->size() - 2].yaw;
  return true;
}

}  // namespace costmap2d
}  // namespace mppi
