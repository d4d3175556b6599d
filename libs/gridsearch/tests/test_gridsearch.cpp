// BestFirstSearch on a small 4-connected grid graph: A* against Dijkstra,
// a search run in slices against one run in one go, the budget, unreachable
// goals, Theta*'s shortcuts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "mppi/gridsearch/best_first.hpp"

using mppi::gridsearch::BestFirstSearch;
using mppi::gridsearch::Mode;
using mppi::gridsearch::Status;

namespace {

struct Grid {
  int nx = 0, ny = 0, goal = 0;
  std::vector<char> blocked;
  bool use_heuristic = true;
  int successor_count() const { return 4; }
  int successor(int s, int k) const {
    static const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
    const int x = s % nx + dx[k], y = s / nx + dy[k];
    return x < 0 || y < 0 || x >= nx || y >= ny ? -1 : y * nx + x;
  }
  double move_cost(int, int, int n) const { return blocked[static_cast<std::size_t>(n)] ? -1.0 : 1.0; }
  double heuristic(int n) const {
    return use_heuristic ? std::abs(n % nx - goal % nx) + std::abs(n / nx - goal / nx) : 0.0;
  }
  double straight_length(int a, int b) const { return std::hypot(b % nx - a % nx, b / nx - a / nx); }
  double line_cost(int a, int b) const {
    // Sampled line of sight (fine enough for this test's open grid).
    const double ax = a % nx, ay = a / nx, bx = b % nx, by = b / nx;
    for (int i = 0; i <= 100; ++i) {
      const double t = i / 100.0;
      const int x = static_cast<int>(std::lround(ax + t * (bx - ax))), y = static_cast<int>(std::lround(ay + t * (by - ay)));
      if (blocked[static_cast<std::size_t>(y * nx + x)]) return -1.0;
    }
    return straight_length(a, b);
  }
};

Grid random_grid(unsigned seed, double fill) {
  Grid g;
  g.nx = 30;
  g.ny = 20;
  g.blocked.assign(static_cast<std::size_t>(g.nx * g.ny), 0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto& b : g.blocked) b = u(rng) < fill;
  g.blocked[0] = 0;
  g.goal = g.nx * g.ny - 1;
  g.blocked[static_cast<std::size_t>(g.goal)] = 0;
  return g;
}

}  // namespace

TEST(GridSearch, AStarCostEqualsDijkstraOnRandomGrids) {
  int found = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    Grid g = random_grid(seed, 0.3);
    BestFirstSearch a, d;
    a.begin(g.blocked.size(), 0, g.goal, g.heuristic(0), 0, Mode::kAStar);
    const Status sa = a.run(g);
    g.use_heuristic = false;
    d.begin(g.blocked.size(), 0, g.goal, 0.0, 0, Mode::kAStar);
    const Status sd = d.run(g);
    ASSERT_EQ(sa, sd) << "seed " << seed;
    if (sa != Status::kFound) {
      EXPECT_EQ(sa, Status::kUnreachable);
      continue;
    }
    ++found;
    EXPECT_DOUBLE_EQ(a.cost_to(g.goal), d.cost_to(g.goal)) << "seed " << seed;
    EXPECT_LE(a.expansions(), d.expansions());
    std::vector<int> p;
    a.path(&p);
    ASSERT_FALSE(p.empty());
    EXPECT_EQ(p.front(), 0);
    EXPECT_EQ(p.back(), g.goal);
    EXPECT_EQ(static_cast<double>(p.size() - 1), a.cost_to(g.goal));  // unit moves
    for (std::size_t i = 1; i < p.size(); ++i) {
      EXPECT_FALSE(g.blocked[static_cast<std::size_t>(p[i])]);
      EXPECT_EQ(std::abs(p[i] % g.nx - p[i - 1] % g.nx) + std::abs(p[i] / g.nx - p[i - 1] / g.nx), 1);
    }
  }
  EXPECT_GT(found, 10);  // the fill leaves most grids passable
}

TEST(GridSearch, SlicedSearchGivesTheSamePathAsOneRun) {
  Grid g = random_grid(7, 0.25);
  BestFirstSearch one, sliced;
  one.begin(g.blocked.size(), 0, g.goal, g.heuristic(0), 0, Mode::kAStar);
  ASSERT_EQ(one.run(g), Status::kFound);
  sliced.begin(g.blocked.size(), 0, g.goal, g.heuristic(0), 0, Mode::kAStar);
  int calls = 0;
  Status s;
  while ((s = sliced.run(g, 5)) == Status::kRunning) ++calls;
  EXPECT_EQ(s, Status::kFound);
  EXPECT_GT(calls, 3);
  EXPECT_EQ(sliced.expansions(), one.expansions());
  std::vector<int> a, b;
  one.path(&a);
  sliced.path(&b);
  EXPECT_EQ(a, b);
  // A finished search answers the same again, and a new one starts clean.
  EXPECT_EQ(sliced.run(g, 5), Status::kFound);
  sliced.begin(g.blocked.size(), 0, 1, g.heuristic(0), 0, Mode::kAStar);
  EXPECT_EQ(sliced.run(g), Status::kFound);
  sliced.path(&b);
  EXPECT_EQ(b, (std::vector<int>{0, 1}));
}

TEST(GridSearch, BudgetAndUnreachable) {
  Grid g = random_grid(3, 0.0);
  BestFirstSearch s;
  s.begin(g.blocked.size(), 0, g.goal, 0.0, 10, Mode::kAStar);
  EXPECT_EQ(s.run(g), Status::kBudget);
  EXPECT_EQ(s.expansions(), 10u);
  std::vector<int> p{1, 2};
  s.path(&p);
  EXPECT_TRUE(p.empty());
  // A wall across the grid: every reachable node is expanded, no more.
  for (int y = 0; y < g.ny; ++y) g.blocked[static_cast<std::size_t>(y * g.nx + 10)] = 1;
  s.begin(g.blocked.size(), 0, g.goal, g.heuristic(0), 0, Mode::kAStar);
  EXPECT_EQ(s.run(g), Status::kUnreachable);
  EXPECT_EQ(s.expansions(), static_cast<std::size_t>(10 * g.ny));
}

TEST(GridSearch, ThetaStarShortcutsAnOpenGrid) {
  Grid g = random_grid(1, 0.0);
  BestFirstSearch s;
  s.begin(g.blocked.size(), 0, g.goal, g.straight_length(0, g.goal), 0, Mode::kThetaStar);
  ASSERT_EQ(s.run(g), Status::kFound);
  std::vector<int> p;
  s.path(&p);
  EXPECT_EQ(p, (std::vector<int>{0, g.goal}));  // one straight segment
  EXPECT_NEAR(s.cost_to(g.goal), std::hypot(g.nx - 1, g.ny - 1), 1e-9);
}
