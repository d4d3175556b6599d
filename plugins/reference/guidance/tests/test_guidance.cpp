// The `guidance` reference provider and its VoxelPlanner: a path through the
// one gap of a wall (never through a closed cell), unknown-space policies,
// unreachable goals given up at once with one line, a search spread over
// cycles, a carrot along the path, a replan when the path becomes blocked,
// stall detection with the recoveries in order, then the mission given up,
// and the parameters' bad values.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "guidance.hpp"
#include "mppi/mission.hpp"
#include "mppi/voxel_grid.hpp"
#include "voxel_planner.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using guidance::UnknownSpace;
using guidance::VoxelPlanner;
using guidance::VoxelPlannerParams;
using gridsearch::Status;
using Params = std::map<std::string, ParamValue>;
using P3 = std::array<double, 3>;

class Lines final : public Logger {
 public:
  void log(Level level, const std::string& m) override {
    if (level == Level::kError) errors.push_back(m);
  }
  std::vector<std::string> errors;
};

// 20 x 12 x 5 m, 1 m cells in x and y, 0.5 m layers: a wall at x = 10 with one
// gap at y = 9, z in [1, 2) m.
VoxelGrid wall_map(Cell fill = Cell::kFree) {
  GridGeometry g;
  g.size = {20, 12, 10};
  g.resolution = {1.0, 1.0, 0.5};
  VoxelGrid m(g, fill);
  for (int iz = 0; iz < 10; ++iz)
    for (int iy = 0; iy < 12; ++iy)
      if (!(iy == 9 && (iz == 2 || iz == 3))) m.set(10, iy, iz, Cell::kOccupied);
  return m;
}

VoxelPlannerParams small_params() {
  VoxelPlannerParams p;
  p.clearance = 0.4;
  p.inflation_radius = 1.0;
  p.z_min = 0.25;
  p.z_max = 4.75;
  return p;
}

void expect_open(const VoxelPlanner& pl, const std::vector<P3>& path) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    EXPECT_FALSE(pl.segment_blocked(path[i], path[i + 1]))
        << "segment " << i << " (" << path[i][0] << ", " << path[i][1] << ", " << path[i][2] << ") -> ("
        << path[i + 1][0] << ", " << path[i + 1][1] << ", " << path[i + 1][2] << ")";
}

TEST(VoxelPlanner, GoesThroughTheOneGapAndNeverThroughAClosedCell) {
  const VoxelGrid m = wall_map();
  std::size_t astar_vertices = 0;
  for (auto mode : {gridsearch::Mode::kAStar, gridsearch::Mode::kThetaStar}) {
    VoxelPlanner pl;
    VoxelPlannerParams pp = small_params();
    pp.mode = mode;
    pl.set_params(pp);
    pl.prepare(m);
    std::string why;
    ASSERT_TRUE(pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why)) << why;
    ASSERT_EQ(pl.step(0), Status::kFound);
    std::vector<P3> path;
    pl.path(&path);
    ASSERT_GE(path.size(), 3u);
    EXPECT_EQ(path.front(), (P3{2.5, 2.5, 1.25}));
    EXPECT_EQ(path.back(), (P3{17.5, 2.5, 1.25}));
    expect_open(pl, path);
    // It crosses the wall's plane in the gap.
    bool through_gap = false;
    for (const P3& q : path)
      if (std::fabs(q[0] - 10.5) < 0.6) through_gap = std::fabs(q[1] - 9.5) < 0.6 && q[2] > 0.9 && q[2] < 2.1;
    EXPECT_TRUE(through_gap);
    EXPECT_LE(path.size(), 10u);  // A* shortened by line of sight, Theta* any-angle
    if (mode == gridsearch::Mode::kAStar) {
      // Without the shortcuts: one vertex per cell.
      pp.smooth = false;
      pl.set_params(pp);
      ASSERT_TRUE(pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why)) << why;
      ASSERT_EQ(pl.step(0), Status::kFound);
      pl.path(&path);
      astar_vertices = path.size();
      EXPECT_GT(astar_vertices, 15u);
      expect_open(pl, path);
    }
  }
}

TEST(VoxelPlanner, SlicedSearchEndsWithTheSamePath) {
  const VoxelGrid m = wall_map();
  VoxelPlanner a, b;
  a.set_params(small_params());
  b.set_params(small_params());
  a.prepare(m);
  // b's field in slices of 200 cell updates.
  b.prepare_begin(m);
  int field_slices = 1;
  while (!b.prepare_step(200)) ++field_slices;
  EXPECT_GT(field_slices, 10);
  EXPECT_TRUE(b.prepared());
  for (double x = 0.5; x < 20; x += 1.0)
    for (double z = 0.25; z < 5; z += 0.5) EXPECT_EQ(a.field_at({x, 9.5, z}), b.field_at({x, 9.5, z}));
  std::string why;
  ASSERT_TRUE(a.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why));
  ASSERT_TRUE(b.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why));
  ASSERT_EQ(a.step(0), Status::kFound);
  int slices = 1;
  while (b.step(50) == Status::kRunning) ++slices;
  EXPECT_GT(slices, 3);
  std::vector<P3> pa, pb;
  a.path(&pa);
  b.path(&pb);
  EXPECT_EQ(pa, pb);
}

TEST(VoxelPlanner, UnknownSpacePolicies) {
  // The whole map unknown except the wall: forbidden finds nothing, free and costly go through the gap.
  VoxelGrid m = wall_map(Cell::kUnknown);
  m.set(2, 2, 2, Cell::kFree);
  for (UnknownSpace u : {UnknownSpace::kFree, UnknownSpace::kCostly, UnknownSpace::kForbidden}) {
    VoxelPlanner pl;
    VoxelPlannerParams pp = small_params();
    pp.unknown = u;
    pl.set_params(pp);
    pl.prepare(m);
    std::string why;
    bool unreachable = false;
    const bool began = pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why, &unreachable);
    if (u == UnknownSpace::kForbidden) {
      // The goal's cell is unknown: closed, and no open cell near it.
      EXPECT_FALSE(began);
      EXPECT_TRUE(unreachable);
      EXPECT_NE(why.find("unknown space forbidden"), std::string::npos) << why;
      continue;
    }
    ASSERT_TRUE(began) << why;
    EXPECT_EQ(pl.step(0), Status::kFound) << guidance::unknown_space_name(u);
  }
  // Costly: a known free corridor is preferred to a shorter unknown one.
  VoxelGrid k = wall_map(Cell::kUnknown);
  for (int ix = 0; ix < 20; ++ix)
    for (int iz = 2; iz <= 3; ++iz) k.set(ix, 9, iz, Cell::kFree);
  for (int iy = 0; iy <= 9; ++iy)
    for (int iz = 2; iz <= 3; ++iz) {
      k.set(2, iy, iz, Cell::kFree);
      k.set(17, iy, iz, Cell::kFree);
    }
  VoxelPlanner pl;
  VoxelPlannerParams pp = small_params();
  pp.unknown = UnknownSpace::kCostly;
  pp.unknown_cost = 5.0;
  pl.set_params(pp);
  pl.prepare(k);
  std::string why;
  ASSERT_TRUE(pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why)) << why;
  ASSERT_EQ(pl.step(0), Status::kFound);
  std::vector<P3> path;
  pl.path(&path);
  for (const P3& q : path) EXPECT_GE(pl.field_at(q), 0.f);
}

TEST(VoxelPlanner, UnreachableGoals) {
  VoxelGrid m = wall_map();
  m.set(10, 9, 2, Cell::kOccupied);
  m.set(10, 9, 3, Cell::kOccupied);  // the gap closed
  VoxelPlanner pl;
  pl.set_params(small_params());
  pl.prepare(m);
  std::string why;
  bool unreachable = false;
  // Outside the map, and inside an obstacle: refused at begin().
  EXPECT_FALSE(pl.begin({2.5, 2.5, 1.25}, {25.0, 2.5, 1.25}, &why, &unreachable));
  EXPECT_TRUE(unreachable);
  EXPECT_NE(why.find("outside the map"), std::string::npos) << why;
  EXPECT_FALSE(pl.begin({2.5, 2.5, 1.25}, {10.5, 2.5, 1.25}, &why, &unreachable));
  EXPECT_TRUE(unreachable);
  EXPECT_NE(why.find("inside an obstacle"), std::string::npos) << why;
  // Behind a closed wall: the search runs out of cells.
  ASSERT_TRUE(pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why, &unreachable)) << why;
  EXPECT_EQ(pl.step(0), Status::kUnreachable);
  // A small budget is not unreachability.
  VoxelPlannerParams pp = small_params();
  pp.max_expansions = 10;
  pl.set_params(pp);
  pl.prepare(wall_map());
  ASSERT_TRUE(pl.begin({2.5, 2.5, 1.25}, {17.5, 2.5, 1.25}, &why));
  EXPECT_EQ(pl.step(0), Status::kBudget);
  EXPECT_EQ(pl.expansions(), 10u);
}

struct World {
  VoxelGrid map = wall_map();
  MissionSpec mission;
  Lines log;
  InitContext ctx;
  World() {
    mission.start_position = {2.5, 2.5, 1.25};
    mission.goals = {MissionGoal{{17.5, 2.5, 1.25}, false, 0.0}};
    mission.goal_tolerance = 0.5;
    mission.max_speed = 1.5;
    ctx.map = &map;
    ctx.mission = &mission;
    ctx.logger = &log;
    ctx.instance = "reference";
  }
  std::unique_ptr<Guidance> make(const Params& params, std::string* error) {
    auto p = std::make_unique<Guidance>();
    ParameterDeclarer d;
    p->declare_parameters(d);
    for (const auto& s : d.specs())
      if (!s->required) s->assign(s->default_value);
    for (const auto& [k, v] : params) {
      const ParamSpec* s = d.find(k);
      if (!s) {
        *error = "no parameter '" + k + "'";
        return nullptr;
      }
      if (!s->IsValid(v, error)) return nullptr;
      s->assign(v);
    }
    if (!p->init(ctx, error)) return nullptr;
    return p;
  }
};

ReferenceInput at(const P3& p, double t) {
  ReferenceInput in;
  in.time = t;
  in.pose = Pose::from_yaw(p, 0.0);
  return in;
}

const Params kParams = {{"clearance", 0.4}, {"inflation_radius", 1.0}, {"z_min", 0.25}, {"lookahead", 3.0}};

TEST(Guidance, PlansInSlicesThenTracksACarrotAlongThePath) {
  World w;
  std::string err;
  Params prm = kParams;
  prm["expansions_per_cycle"] = 20;
  prm["field_cells_per_cycle"] = 500;
  auto g = w.make(prm, &err);
  ASSERT_TRUE(g) << err;
  // While the search runs the goal itself is the reference.
  const Reference& r0 = g->update(at({2.5, 2.5, 1.25}, 0.0));
  EXPECT_TRUE(g->planning());
  EXPECT_EQ(r0.goal.position, (P3{17.5, 2.5, 1.25}));
  EXPECT_EQ(r0.path_size, 0);
  int cycles = 1;
  while (g->planning() && cycles < 10000) g->update(at({2.5, 2.5, 1.25}, 0.02 * cycles++));
  ASSERT_FALSE(g->planning());
  EXPECT_GT(cycles, 3);
  ASSERT_GE(g->path().size(), 3u);
  const Reference& r = g->update(at({2.5, 2.5, 1.25}, 0.02 * cycles));
  ASSERT_GE(r.path_size, 3);
  // The carrot: on the path, lookahead (3 m) from the start, towards the gap (y grows).
  const P3 c = r.goal.position;
  EXPECT_NEAR(std::sqrt((c[0] - 2.5) * (c[0] - 2.5) + (c[1] - 2.5) * (c[1] - 2.5) + (c[2] - 1.25) * (c[2] - 1.25)), 3.0,
              0.05);
  EXPECT_GT(c[1], 3.5);
  EXPECT_FALSE(g->planner().segment_blocked({2.5, 2.5, 1.25}, c));
  EXPECT_EQ(g->plans(), 1);
  EXPECT_TRUE(w.log.errors.empty());
}

TEST(Guidance, SpeedGovernorSlowsNearObstaclesAndBeforeUnseenSpace) {
  World w;
  std::string err;
  Params on = kParams;
  on["slow_distance"] = 1.0;  // (default 0: off)
  auto g = w.make(on, &err);
  ASSERT_TRUE(g) << err;
  g->update(at({2.5, 2.5, 1.25}, 0.0));
  ASSERT_FALSE(g->planning());
  // Far from the wall, the path known free to the goal: the mission's 1.5 m/s.
  EXPECT_DOUBLE_EQ(g->update(at({2.5, 2.5, 1.25}, 0.02)).speed_limit, 1.5);
  // 0.7 m from the wall's cells: min_speed + (1.5 - min_speed) * 0.7 / slow_distance.
  EXPECT_NEAR(g->update(at({9.3, 2.5, 1.25}, 0.04)).speed_limit, 0.5 + 1.0 * 0.7, 1e-9);
  // Unknown cells across the path 0.5-1.5 m ahead: at most sqrt(2 a (s - 0.5)) with s <= 1.5 m.
  for (int iz = 0; iz < 10; ++iz)
    for (int iy = 0; iy < 12; ++iy) w.map.set(3, iy, iz, Cell::kUnknown);
  const double v = g->update(at({2.5, 2.5, 1.25}, 0.06)).speed_limit;
  EXPECT_LE(v, std::sqrt(2.0 * 1.0 * 1.0) + 1e-9);
  EXPECT_GE(v, 0.5);
  // In an unknown cell: min_speed.
  EXPECT_DOUBLE_EQ(g->update(at({3.5, 2.5, 1.25}, 0.08)).speed_limit, 0.5);
  // Both parts off: the mission's limit again.
  Params off = kParams;
  off["slow_distance"] = 0.0;
  off["brake_deceleration"] = 0.0;
  auto g2 = w.make(off, &err);
  ASSERT_TRUE(g2) << err;
  g2->update(at({2.5, 2.5, 1.25}, 0.0));
  EXPECT_DOUBLE_EQ(g2->update(at({3.5, 2.5, 1.25}, 0.02)).speed_limit, 1.5);
  EXPECT_DOUBLE_EQ(g2->update(at({9.3, 2.5, 1.25}, 0.04)).speed_limit, 1.5);
}

TEST(Guidance, ReplansWhenThePathBecomesBlocked) {
  World w;
  std::string err;
  Params prm = kParams;
  prm["replan_period"] = 100.0;  // only a blocked path replans
  auto g = w.make(prm, &err);
  ASSERT_TRUE(g) << err;
  g->update(at({2.5, 2.5, 1.25}, 0.0));
  ASSERT_FALSE(g->planning());
  ASSERT_EQ(g->plans(), 1);
  // A change off the path: no plan.
  w.map.set(0, 0, 9, Cell::kOccupied);
  g->update(at({2.5, 2.5, 1.25}, 0.1));
  EXPECT_EQ(g->plans(), 1);
  // Open a second gap low down at y = 2 and close the first one: a new path through the new gap.
  w.map.set(10, 2, 2, Cell::kFree);
  w.map.set(10, 2, 3, Cell::kFree);
  w.map.set(10, 9, 2, Cell::kOccupied);
  w.map.set(10, 9, 3, Cell::kOccupied);
  g->update(at({2.5, 2.5, 1.25}, 0.2));
  EXPECT_EQ(g->plans(), 2);
  ASSERT_GE(g->path().size(), 2u);
  double ymax = 0.0;
  for (const P3& q : g->path()) ymax = std::max(ymax, q[1]);
  EXPECT_LT(ymax, 5.0);
}

TEST(Guidance, AGoalBehindAClosedWallIsGivenUpAtOnce) {
  World w;
  w.map.set(10, 9, 2, Cell::kOccupied);
  w.map.set(10, 9, 3, Cell::kOccupied);
  std::string err;
  auto g = w.make(kParams, &err);
  ASSERT_TRUE(g) << err;
  g->update(at({2.5, 2.5, 1.25}, 0.0));
  std::string why;
  ASSERT_TRUE(g->mission_failed(&why));
  EXPECT_NE(why.find("goal 1 of 1"), std::string::npos) << why;
  EXPECT_NE(why.find("cannot be reached"), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos);
  ASSERT_EQ(w.log.errors.size(), 1u);
  // The pose is held.
  const Reference& r = g->update(at({2.6, 2.5, 1.25}, 0.1));
  EXPECT_EQ(r.goal.position, (P3{2.5, 2.5, 1.25}));
  EXPECT_EQ(w.log.errors.size(), 1u);
  bool found = false;
  for (const Metric& m : g->metrics())
    if (m.key == "guidance_failed") found = m.value == 1.0;
  EXPECT_TRUE(found);
}

TEST(Guidance, AGoalOutsideTheMapOrInAnObstacleIsGivenUpAtOnce) {
  for (const P3& goal : {P3{30.0, 2.5, 1.25}, P3{10.5, 4.5, 1.25}}) {
    World w;
    w.mission.goals = {MissionGoal{goal, false, 0.0}};
    std::string err;
    auto g = w.make(kParams, &err);
    ASSERT_TRUE(g) << err;
    g->update(at({2.5, 2.5, 1.25}, 0.0));
    std::string why;
    EXPECT_TRUE(g->mission_failed(&why));
    EXPECT_TRUE(why.find("outside the map") != std::string::npos || why.find("inside an obstacle") != std::string::npos)
        << why;
  }
}

TEST(Guidance, AStallRunsTheRecoveriesInOrderThenGivesUp) {
  World w;
  std::string err;
  Params prm = kParams;
  prm["stuck_time"] = 2.0;
  prm["recovery_time"] = 1.0;
  prm["climb_height"] = 1.0;
  auto g = w.make(prm, &err);
  ASSERT_TRUE(g) << err;
  const P3 p{2.5, 2.5, 1.25};  // the vehicle never moves
  double t = 0.0;
  std::vector<int> seen;
  std::string why;
  for (; t < 60.0 && !g->mission_failed(&why); t += 0.02) {
    const Reference& r = g->update(at(p, t));
    if (g->active_recovery() == static_cast<int>(Guidance::Recovery::kClimb)) {
      EXPECT_NEAR(r.goal.position[2], 2.25, 1e-9);
      EXPECT_EQ(r.extension[GoalSequence::kExtensionCount], 2.f);
    }
    if (g->active_recovery() == static_cast<int>(Guidance::Recovery::kBackOff)) {
      EXPECT_LT(r.goal.position[1], p[1] + 1e-9);  // away from the carrot (which leads to y = 9)
    }
    if (seen.empty() || g->stuck_events() != static_cast<int>(seen.size())) seen.push_back(g->stuck_events());
  }
  ASSERT_TRUE(g->mission_failed(&why));
  EXPECT_NE(why.find("every recovery failed (replan, climb, back_off, replan_unknown_free)"), std::string::npos) << why;
  for (int k = 0; k < static_cast<int>(Guidance::Recovery::kCount); ++k)
    EXPECT_EQ(g->recoveries(static_cast<Guidance::Recovery>(k)), 1) << Guidance::recovery_name(static_cast<Guidance::Recovery>(k));
  EXPECT_EQ(g->stuck_events(), 5);
  // Five stalls of 2 s plus two recoveries of 1 s, give or take a cycle each.
  EXPECT_NEAR(t, 5 * 2.0 + 2 * 1.0, 0.2);
  double longest = 0.0;
  for (const Metric& m : g->metrics())
    if (m.key == "guidance_longest_no_progress_s") longest = m.value;
  EXPECT_NEAR(longest, t, 0.1);
}

TEST(Guidance, ProgressResetsTheRecoveries) {
  World w;
  std::string err;
  Params prm = kParams;
  prm["stuck_time"] = 2.0;
  prm["recoveries"] = std::vector<std::string>{"replan"};
  auto g = w.make(prm, &err);
  ASSERT_TRUE(g) << err;
  double t = 0.0;
  // Stall for 2.5 s (one replan), then move along the path, then stall again: replan again, not a give-up.
  for (; t < 2.5; t += 0.02) g->update(at({2.5, 2.5, 1.25}, t));
  EXPECT_EQ(g->recoveries(Guidance::Recovery::kReplan), 1);
  const std::vector<P3> path = g->path();
  ASSERT_GE(path.size(), 2u);
  const P3 a = path[0], b = path[1];
  for (int k = 1; k <= 10; ++k, t += 0.1) {
    const double s = 0.1 * k;
    g->update(at({a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])}, t));
  }
  const P3 q = {b[0], b[1], b[2]};
  for (double t1 = t + 2.5; t < t1; t += 0.02) g->update(at(q, t));
  std::string why;
  EXPECT_FALSE(g->mission_failed(&why)) << why;
  EXPECT_EQ(g->recoveries(Guidance::Recovery::kReplan), 2);
}

TEST(Guidance, BadParameters) {
  World w;
  std::string err;
  EXPECT_FALSE(w.make({{"max_expansions", 0}}, &err));
  EXPECT_NE(err.find("[1,"), std::string::npos) << err;
  EXPECT_FALSE(w.make({{"max_expansions", -5}}, &err));
  EXPECT_FALSE(w.make({{"expansions_per_cycle", 0}}, &err));
  EXPECT_FALSE(w.make({{"unknown_space", std::string("maybe")}}, &err));
  EXPECT_NE(err.find("costly"), std::string::npos) << err;
  EXPECT_FALSE(w.make({{"recoveries", std::vector<std::string>{"replan", "pray"}}}, &err));
  EXPECT_FALSE(w.make({{"clearance", 1.0}, {"inflation_radius", 0.5}}, &err));
  EXPECT_NE(err.find("inflation_radius"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  // No map: a one-line reason.
  w.ctx.map = nullptr;
  EXPECT_FALSE(w.make({}, &err));
  EXPECT_NE(err.find("map"), std::string::npos) << err;
}

}  // namespace
