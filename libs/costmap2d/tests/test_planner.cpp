// A* optimality against a reference Dijkstra, Theta* line of sight, failure
// reasons, unknown-space policies, the expansion budget and buffer reuse.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <queue>
#include <random>

#include "mppi/costmap2d/planner.hpp"

// Counts heap allocations (replans must not allocate).
static std::atomic<long> g_allocs{0};
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace mppi::costmap2d;

namespace {

Costmap2D grid(int nx, int ny, double res = 0.1) {
  CostmapGeometry g;
  g.nx = nx;
  g.ny = ny;
  g.resolution = res;
  g.origin_x = 0.0;
  g.origin_y = 0.0;
  return Costmap2D(g, FREE_SPACE);
}

void centre(const Costmap2D& m, int x, int y, double* wx, double* wy) { m.map_to_world(x, y, wx, wy); }

// The documented cost model, written out for 8-neighbour moves: an
// orthogonal move touches its two cells, a diagonal one also the two corner
// cells; any blocked cell forbids the move.
double cell_value(std::uint8_t v, const PlannerParams& p) {
  if (v == NO_INFORMATION)
    return p.unknown == UnknownSpace::kFree ? 0.0 : p.unknown == UnknownSpace::kCostly ? p.unknown_cost : -1.0;
  return v >= p.lethal_cost ? -1.0 : v;
}

double dijkstra(const Costmap2D& m, const PlannerParams& p, int sx, int sy, int gx, int gy) {
  const int nx = m.nx(), ny = m.ny();
  std::vector<double> d(m.cell_count(), INFINITY);
  using Q = std::pair<double, int>;
  std::priority_queue<Q, std::vector<Q>, std::greater<Q>> q;
  d[sy * nx + sx] = 0;
  q.push({0, sy * nx + sx});
  while (!q.empty()) {
    auto [dist, n] = q.top();
    q.pop();
    if (dist > d[n]) continue;
    const int x = n % nx, y = n / nx;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const int xn = x + dx, yn = y + dy;
        if (xn < 0 || yn < 0 || xn >= nx || yn >= ny) continue;
        std::vector<double> cs = {cell_value(m.at(x, y), p), cell_value(m.at(xn, yn), p)};
        if (dx && dy) {
          cs.push_back(cell_value(m.at(xn, y), p));
          cs.push_back(cell_value(m.at(x, yn), p));
        }
        double sum = 0;
        bool ok = true;
        for (double c : cs) {
          ok &= c >= 0;
          sum += c;
        }
        if (!ok) continue;
        const double len = (dx && dy ? std::sqrt(2.0) : 1.0) * m.resolution();
        const double c = len * (1 + p.cost_penalty * (sum / cs.size()) / 252.0);
        const int nn = yn * nx + xn;
        if (d[n] + c < d[nn]) {
          d[nn] = d[n] + c;
          q.push({d[nn], nn});
        }
      }
  }
  return d[gy * nx + gx];
}

void random_costs(Costmap2D* m, std::mt19937& rng, double p_block) {
  std::uniform_real_distribution<double> u(0, 1);
  for (int y = 0; y < m->ny(); ++y)
    for (int x = 0; x < m->nx(); ++x) {
      const double r = u(rng);
      m->set(x, y, r < p_block ? LETHAL_OBSTACLE
                   : r < p_block + 0.05 ? NO_INFORMATION
                   : r < 0.6 ? FREE_SPACE
                             : static_cast<std::uint8_t>(rng() % 253));
    }
}

// Every point sampled densely along the path's segments is in a passable cell.
void expect_clear(const Costmap2D& m, const std::vector<Pose2>& path, const PlannerParams& p) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double len = std::hypot(path[i + 1].x - path[i].x, path[i + 1].y - path[i].y);
    const int n = static_cast<int>(len / (m.resolution() * 0.02)) + 2;
    for (int k = 0; k <= n; ++k) {
      const double t = double(k) / n;
      const double x = path[i].x + t * (path[i + 1].x - path[i].x);
      const double y = path[i].y + t * (path[i + 1].y - path[i].y);
      ASSERT_GE(cell_value(m.at_world(x, y), p), 0.0) << "segment " << i << " at (" << x << ", " << y << ")";
    }
  }
}

}  // namespace

TEST(Planner, AStarIsOptimalAgainstDijkstra) {
  std::mt19937 rng(2024);
  int solved = 0, unreachable = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Costmap2D m = grid(16, 13);
    random_costs(&m, rng, trial % 2 ? 0.2 : 0.35);
    PlannerParams p;
    p.cost_penalty = trial % 3 == 0 ? 0.0 : 2.0 + trial % 5;
    p.unknown = trial % 2 ? UnknownSpace::kCostly : UnknownSpace::kForbidden;
    p.lethal_cost = trial % 4 == 0 ? 200 : 253;
    const int sx = static_cast<int>(rng() % 16), sy = static_cast<int>(rng() % 13);
    const int gx = static_cast<int>(rng() % 16), gy = static_cast<int>(rng() % 13);
    if (cell_value(m.at(sx, sy), p) < 0 || cell_value(m.at(gx, gy), p) < 0) continue;
    double wsx, wsy, wgx, wgy;
    centre(m, sx, sy, &wsx, &wsy);
    centre(m, gx, gy, &wgx, &wgy);
    GridPlanner planner(p);
    std::vector<Pose2> path;
    std::string err;
    const double want = dijkstra(m, p, sx, sy, gx, gy);
    const bool ok = planner.plan(m, wsx, wsy, wgx, wgy, &path, &err);
    if (std::isinf(want)) {
      EXPECT_FALSE(ok) << "trial " << trial;
      EXPECT_NE(err.find("unreachable"), std::string::npos) << err;
      EXPECT_TRUE(path.empty());
      ++unreachable;
      continue;
    }
    ASSERT_TRUE(ok) << "trial " << trial << ": " << err;
    ++solved;
    EXPECT_NEAR(planner.last_cost(), want, 1e-9 * (1 + want)) << "trial " << trial;
    // The path: 8-neighbour steps from the start cell to the goal cell, whose
    // costs add up to last_cost().
    const auto& cells = planner.last_cells();
    ASSERT_FALSE(cells.empty());
    EXPECT_EQ(cells.front(), sy * 16 + sx);
    EXPECT_EQ(cells.back(), gy * 16 + gx);
    double sum = 0;
    for (std::size_t i = 0; i + 1 < cells.size(); ++i) {
      EXPECT_LE(std::abs(cells[i] % 16 - cells[i + 1] % 16), 1);
      EXPECT_LE(std::abs(cells[i] / 16 - cells[i + 1] / 16), 1);
      const double c = planner.segment_cost(m, cells[i], cells[i + 1]);
      ASSERT_GE(c, 0.0);
      sum += c;
    }
    EXPECT_NEAR(sum, want, 1e-9 * (1 + want));
    ASSERT_EQ(path.size(), cells.size() < 2 ? 2u : cells.size());
    EXPECT_DOUBLE_EQ(path.front().x, wsx);
    EXPECT_DOUBLE_EQ(path.back().y, wgy);
    expect_clear(m, path, p);
    for (std::size_t i = 0; i + 1 < path.size(); ++i)
      EXPECT_NEAR(path[i].yaw, std::atan2(path[i + 1].y - path[i].y, path[i + 1].x - path[i].x), 1e-12);
  }
  EXPECT_GT(solved, 20);
  EXPECT_GT(unreachable, 0);
}

TEST(Planner, ThetaStarIsAnyAngleAndClear) {
  // Empty map: one straight segment.
  Costmap2D m = grid(30, 20);
  PlannerParams p;
  p.algorithm = PlannerAlgorithm::kThetaStar;
  p.cost_penalty = 0.0;
  GridPlanner theta(p);
  std::vector<Pose2> path;
  std::string err;
  ASSERT_TRUE(theta.plan(m, 0.25, 0.15, 2.75, 1.65, &path, &err)) << err;
  EXPECT_EQ(theta.last_cells().size(), 2u);
  ASSERT_EQ(path.size(), 2u);
  EXPECT_NEAR(theta.last_cost(), std::hypot(2.5, 1.5), 1e-9);
  EXPECT_NEAR(path[0].yaw, std::atan2(1.5, 2.5), 1e-12);
  EXPECT_NEAR(path[1].yaw, path[0].yaw, 1e-12);
  // A wall with a gap: Theta* bends at the gap, shorter than the grid path.
  for (int y = 0; y < 20; ++y)
    if (y < 12 || y > 13) m.set(15, y, LETHAL_OBSTACLE);
  PlannerParams pa = p;
  pa.algorithm = PlannerAlgorithm::kAStar;
  GridPlanner astar(pa);
  std::vector<Pose2> apath;
  ASSERT_TRUE(astar.plan(m, 0.25, 0.15, 2.75, 0.35, &apath, &err)) << err;
  ASSERT_TRUE(theta.plan(m, 0.25, 0.15, 2.75, 0.35, &path, &err)) << err;
  EXPECT_LT(theta.last_cost(), astar.last_cost());
  EXPECT_LE(path.size(), 5u);
  expect_clear(m, path, p);
  expect_clear(m, apath, pa);
  // Random maps: every segment clear, never more costly than 8-connected
  // Dijkstra allows for an any-angle path... and at least the straight line.
  std::mt19937 rng(77);
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Costmap2D r = grid(24, 18);
    random_costs(&r, rng, 0.15);
    PlannerParams pt = p;
    pt.cost_penalty = trial % 2 ? 3.0 : 0.0;
    GridPlanner t(pt);
    const int sx = static_cast<int>(rng() % 24), sy = static_cast<int>(rng() % 18);
    const int gx = static_cast<int>(rng() % 24), gy = static_cast<int>(rng() % 18);
    if (cell_value(r.at(sx, sy), pt) < 0 || cell_value(r.at(gx, gy), pt) < 0) continue;
    double wsx, wsy, wgx, wgy;
    centre(r, sx, sy, &wsx, &wsy);
    centre(r, gx, gy, &wgx, &wgy);
    const double grid_cost = dijkstra(r, pt, sx, sy, gx, gy);
    const bool ok = t.plan(r, wsx, wsy, wgx, wgy, &path, &err);
    EXPECT_EQ(ok, !std::isinf(grid_cost)) << trial << " " << err;
    if (!ok) continue;
    ++solved;
    expect_clear(r, path, pt);
    EXPECT_GE(t.last_cost() + 1e-9, std::hypot(wgx - wsx, wgy - wsy));
  }
  EXPECT_GT(solved, 10);
}

TEST(Planner, NeverThroughAWall) {
  // A diagonal wall: 8-connected cells with 4-connected gaps between them. No
  // move may slip between two wall cells that touch at a corner.
  Costmap2D m = grid(20, 20);
  for (int i = 0; i < 20; ++i) m.set(i, i, LETHAL_OBSTACLE);
  for (auto algo : {PlannerAlgorithm::kAStar, PlannerAlgorithm::kThetaStar}) {
    PlannerParams p;
    p.algorithm = algo;
    GridPlanner planner(p);
    std::vector<Pose2> path;
    std::string err;
    EXPECT_FALSE(planner.plan(m, 1.55, 0.25, 0.25, 1.55, &path, &err));
    EXPECT_NE(err.find("unreachable"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos);
    EXPECT_TRUE(path.empty());
  }
}

TEST(Planner, FailureReasons) {
  Costmap2D m = grid(20, 10);
  m.set(2, 2, LETHAL_OBSTACLE);
  m.set(15, 5, INSCRIBED_INFLATED_OBSTACLE);
  m.set(10, 8, NO_INFORMATION);
  GridPlanner planner;
  std::vector<Pose2> path;
  std::string err;
  EXPECT_FALSE(planner.plan(m, 0.25, 0.25, 1.55, 0.55, &path, &err));
  EXPECT_NE(err.find("start (0.25, 0.25) is in lethal space (cell (2, 2) cost 254"), std::string::npos) << err;
  EXPECT_FALSE(planner.plan(m, 0.05, 0.05, 1.55, 0.55, &path, &err));
  EXPECT_NE(err.find("goal (1.55, 0.55) is in inscribed space"), std::string::npos) << err;
  EXPECT_FALSE(planner.plan(m, 0.05, 0.05, 1.05, 0.85, &path, &err));
  EXPECT_NE(err.find("goal (1.05, 0.85) is in unknown space"), std::string::npos) << err;
  EXPECT_FALSE(planner.plan(m, -0.5, 0.05, 1.05, 0.55, &path, &err));
  EXPECT_NE(err.find("start (-0.5, 0.05) is off the costmap [0, 2] x [0, 1] m"), std::string::npos) << err;
  EXPECT_FALSE(planner.plan(m, 0.05, 0.05, 1.05, std::nan(""), &path, &err));
  EXPECT_NE(err.find("goal"), std::string::npos) << err;
  // With lethal_cost 254 the inscribed cell is passable.
  PlannerParams p;
  p.lethal_cost = 254;
  GridPlanner lenient(p);
  EXPECT_TRUE(lenient.plan(m, 0.05, 0.05, 1.55, 0.55, &path, &err)) << err;
  // Expansion budget.
  PlannerParams b;
  b.max_expansions = 5;
  GridPlanner budget(b);
  EXPECT_FALSE(budget.plan(m, 0.05, 0.05, 1.95, 0.05, &path, &err));
  EXPECT_NE(err.find("expansion budget of 5 nodes exhausted"), std::string::npos) << err;
  EXPECT_EQ(budget.last_expansions(), 5u);
  // Parameters.
  PlannerParams bad;
  bad.cost_penalty = -1;
  EXPECT_FALSE(bad.validate(&err));
  EXPECT_NE(err.find("cost_penalty"), std::string::npos);
  bad = PlannerParams{};
  bad.lethal_cost = 255;
  EXPECT_THROW(GridPlanner{bad}, std::invalid_argument);
  PlannerAlgorithm a;
  EXPECT_TRUE(parse_planner_algorithm("theta_star", &a));
  EXPECT_EQ(a, PlannerAlgorithm::kThetaStar);
  UnknownSpace u;
  EXPECT_TRUE(parse_unknown_space("costly", &u));
  EXPECT_FALSE(parse_unknown_space("maybe", &u));
}

TEST(Planner, UnknownSpacePolicies) {
  // The only way from left to right crosses a column of unknown cells.
  Costmap2D m = grid(12, 6);
  for (int y = 0; y < 6; ++y) m.set(6, y, NO_INFORMATION);
  double costs[3];
  for (int k = 0; k < 3; ++k) {
    PlannerParams p;
    p.unknown = static_cast<UnknownSpace>(k);
    GridPlanner planner(p);
    std::vector<Pose2> path;
    std::string err;
    const bool ok = planner.plan(m, 0.15, 0.25, 1.05, 0.25, &path, &err);
    if (p.unknown == UnknownSpace::kForbidden) {
      EXPECT_FALSE(ok);
      EXPECT_NE(err.find("unreachable"), std::string::npos) << err;
      EXPECT_NE(err.find("unknown space"), std::string::npos) << err;
    } else {
      ASSERT_TRUE(ok) << err;
      costs[k] = planner.last_cost();
    }
  }
  EXPECT_NEAR(costs[0], 0.9, 1e-9);  // free: 9 cells straight
  // costly: the two moves touching the unknown column pay for it.
  EXPECT_NEAR(costs[1], 0.9 + 2 * 0.1 * 3.0 * (200.0 / 2) / 252.0, 1e-9);
}

TEST(Planner, ReplanAllocatesNothing) {
  Costmap2D m = grid(60, 40);
  std::mt19937 rng(4);
  for (int i = 0; i < 300; ++i)
    m.set(static_cast<int>(rng() % 60), static_cast<int>(rng() % 40), static_cast<std::uint8_t>(rng() % 254));
  m.set(1, 1, FREE_SPACE);
  m.set(58, 38, FREE_SPACE);
  for (auto algo : {PlannerAlgorithm::kAStar, PlannerAlgorithm::kThetaStar}) {
    PlannerParams p;
    p.algorithm = algo;
    GridPlanner planner(p);
    std::vector<Pose2> path;
    std::string err;
    ASSERT_TRUE(planner.plan(m, 0.15, 0.15, 5.85, 3.85, &path, &err)) << err;
    const double first = planner.last_cost();
    const long before = g_allocs.load();
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(planner.plan(m, 0.15, 0.15, 5.85, 3.85, &path, &err)) << err;
    EXPECT_EQ(g_allocs.load() - before, 0);
    EXPECT_DOUBLE_EQ(planner.last_cost(), first);
  }
}
