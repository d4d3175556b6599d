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

// The 8-connected grid of cell centres as a gridsearch graph: a move costs
// length * (1 + cost_penalty * mean(c) / 252) over the cells it touches.
struct GridPlanner::Graph {
  const GridPlanner& pl;
  const Costmap2D& map;
  const std::uint8_t* cells;
  int nx, ny, goal;
  double res;
  bool octile;
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  int successor_count() const { return 8; }
  int successor(int s, int k) const {
    const int xn = s % nx + kDx[k], yn = s / nx + kDy[k];
    if (xn < 0 || yn < 0 || xn >= nx || yn >= ny) return -1;
    return yn * nx + xn;
  }
  double move_cost(int s, int k, int n) const {
    // The move's cells: s, n and, diagonally, the two corner cells (segment_cost()'s arithmetic).
    const float cs = pl.lut_[cells[s]], cn = pl.lut_[cells[n]];
    if (cn < 0.f) return -1.0;
    double sum = double(cs) + double(cn);
    double len = res;
    int count = 2;
    if (k >= 4) {
      const int x = s % nx, y = s / nx, xn = n % nx, yn = n / nx;
      const float c1 = pl.lut_[cells[y * nx + xn]], c2 = pl.lut_[cells[yn * nx + x]];
      if (c1 < 0.f || c2 < 0.f) return -1.0;
      sum = double(cs) + double(c1) + double(c2) + double(cn);
      count = 4;
      len = kSqrt2 * res;
    }
    return len * (1.0 + pl.p_.cost_penalty * (sum / count) / MAX_NON_OBSTACLE);
  }
  double heuristic(int a) const {
    const double dx = std::abs(a % nx - goal % nx), dy = std::abs(a / nx - goal / nx);
    if (octile) return (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy)) * res;
    return std::hypot(dx, dy) * res;
  }
  double straight_length(int a, int b) const {
    return std::hypot(double(b % nx - a % nx), double(b / nx - a / nx)) * res;
  }
  double line_cost(int a, int b) const { return pl.segment_cost(map, a, b); }
};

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

  res_ = map.resolution();
  const int start = static_cast<int>(map.index(six, siy));
  const int goal = static_cast<int>(map.index(gix, giy));
  const Graph graph{*this, map, map.data(), nx, ny, goal, res_, p_.algorithm == PlannerAlgorithm::kAStar};
  const std::size_t budget =
      p_.max_expansions > 0 ? static_cast<std::size_t>(p_.max_expansions) : map.cell_count();
  search_.begin(map.cell_count(), start, goal, graph.heuristic(start), budget,
                p_.algorithm == PlannerAlgorithm::kThetaStar ? gridsearch::Mode::kThetaStar
                                                             : gridsearch::Mode::kAStar);
  const gridsearch::Status st = search_.run(graph);
  last_expansions_ = search_.expansions();
  if (st == gridsearch::Status::kBudget) {
    std::ostringstream os;
    os << "planner: expansion budget of " << budget << " nodes exhausted before reaching the goal "
       << pt(gx, gy) << "; raise max_expansions or plan a shorter leg";
    return fail(os.str());
  }
  if (st != gridsearch::Status::kFound) {
    std::ostringstream os;
    os << "planner: goal " << pt(gx, gy) << " is unreachable from the start " << pt(sx, sy)
       << ": every route crosses cells >= lethal_cost " << p_.lethal_cost
       << (p_.unknown == UnknownSpace::kForbidden ? " or unknown space" : "") << " (" << last_expansions_
       << " cells expanded)";
    return fail(os.str());
  }
  last_cost_ = search_.cost_to(goal);
  search_.path(&cells_);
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
