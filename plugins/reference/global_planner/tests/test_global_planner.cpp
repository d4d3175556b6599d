// The `global_planner` reference provider: a path around a wall, a replan when
// a cell on the path changes (and none without a change), the next goal once
// one is reached, an unreachable goal reported with one line and the pose held,
// an exhausted expansion budget kept apart from unreachability, an external goal.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "global_planner.hpp"
#include "mppi/mission.hpp"
#include "mppi/voxel_grid.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using Params = std::map<std::string, ParamValue>;

class Lines final : public Logger {
 public:
  void log(Level level, const std::string& m) override {
    if (level == Level::kError) errors.push_back(m);
  }
  std::vector<std::string> errors;
};

struct World {
  VoxelGrid map;
  MissionSpec mission;
  Lines log;
  InitContext ctx;
  World() {
    GridGeometry g;
    g.size = {40, 30, 1};
    g.resolution = {0.1, 0.1, 1.0};
    map.reset(g, Cell::kFree);
    for (int iy = 0; iy < 24; ++iy) map.set(20, iy, 0, Cell::kOccupied);  // a wall, open above y = 2.4
    mission.start_position = {0.5, 0.5, 0.0};
    mission.goals = {MissionGoal{{3.5, 0.5, 0.0}, false, 0.0}};
    mission.goal_tolerance = 0.2;
    mission.max_speed = 0.5;
    ctx.map = &map;
    ctx.mission = &mission;
    ctx.logger = &log;
    ctx.instance = "reference";
  }
  std::unique_ptr<GlobalPlanner> make(const Params& params, std::string* error) {
    auto p = std::make_unique<GlobalPlanner>();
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
      s->assign(v);
    }
    if (!p->init(ctx, error)) return nullptr;
    return p;
  }
};

ReferenceInput at(double x, double y, double t = 0.0, double yaw = 0.0) {
  ReferenceInput in;
  in.time = t;
  in.pose = Pose::from_yaw({x, y, 0.0}, yaw);
  return in;
}

const Params kParams = {{"inflation_radius", 0.3}, {"cost_scaling_factor", 5.0}, {"inscribed_radius", 0.1}};

// Every pose of the path on a cell below the planner's lethal cost, and the path goes over the wall's end.
void expect_clear_path(const GlobalPlanner& p, const Reference& r) {
  ASSERT_GE(r.path_size, 3);
  double top = -1.0;
  for (int i = 0; i < r.path_size; ++i) {
    const double x = r.path[i].position[0], y = r.path[i].position[1];
    EXPECT_LT(p.costmap().at_world(x, y), costmap2d::INSCRIBED_INFLATED_OBSTACLE)
        << "pose " << i << " (" << x << ", " << y << ")";
    top = std::max(top, y);
  }
  EXPECT_GT(top, 2.4);
}

TEST(GlobalPlanner, PlansAroundTheWallFromThePoseToTheGoal) {
  for (const char* algo : {"astar", "theta_star"}) {
    SCOPED_TRACE(algo);
    World s;
    Params params = kParams;
    params["algorithm"] = std::string(algo);
    std::string err;
    auto p = s.make(params, &err);
    ASSERT_TRUE(p) << err;
    const Reference& r = p->update(at(0.5, 0.5));
    expect_clear_path(*p, r);
    EXPECT_NEAR(r.path[0].position[0], 0.5, 1e-9);
    EXPECT_NEAR(r.path[r.path_size - 1].position[0], 3.5, 1e-9);
    EXPECT_NEAR(r.path[r.path_size - 1].position[1], 0.5, 1e-9);
    EXPECT_NEAR(r.goal.position[0], 3.5, 1e-9);
    EXPECT_EQ(r.goal_count, 1);
    EXPECT_FALSE(p->complete());
    EXPECT_EQ(p->plans(), 1);
    double len = 0.0;
    for (int i = 1; i < r.path_size; ++i)
      len += std::hypot(r.path[i].position[0] - r.path[i - 1].position[0],
                        r.path[i].position[1] - r.path[i - 1].position[1]);
    EXPECT_GT(len, 2.0 * std::hypot(1.5, 1.9));  // over the top of the wall and back down
    EXPECT_TRUE(s.log.errors.empty());
  }
}

TEST(GlobalPlanner, ReplansWhenACellOnThePathChangesAndNotOtherwise) {
  World s;
  std::string err;
  auto p = s.make(kParams, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(0.5, 0.5));
  const std::uint64_t v0 = r.path_version;
  p->update(at(0.55, 0.55, 0.1));
  EXPECT_EQ(p->plans(), 1);
  EXPECT_EQ(r.path_version, v0);
  // Block the path where it crosses the wall's end: the new path goes around the new obstacle.
  int ix = 0, iy = 0;
  for (int i = 0; i < r.path_size; ++i) {
    p->costmap().world_to_map(r.path[i].position[0], r.path[i].position[1], &ix, &iy);
    if (ix == 20) break;
  }
  ASSERT_EQ(ix, 20);
  for (int y = 24; y < 27; ++y) s.map.set(20, y, 0, Cell::kOccupied);
  p->update(at(0.6, 0.6, 0.2));
  EXPECT_EQ(p->plans(), 2);
  EXPECT_NE(r.path_version, v0);
  EXPECT_EQ(p->costmap().at(20, 25), costmap2d::LETHAL_OBSTACLE);
  expect_clear_path(*p, r);
  for (int i = 0; i < r.path_size; ++i) {
    int cx, cy;
    p->costmap().world_to_map(r.path[i].position[0], r.path[i].position[1], &cx, &cy);
    EXPECT_FALSE(cx == 20 && cy < 27) << "pose " << i;
  }
}

TEST(GlobalPlanner, UnreachableGoalIsReportedOnceAndThePoseIsHeld) {
  World s;
  for (int iy = 24; iy < 30; ++iy) s.map.set(20, iy, 0, Cell::kOccupied);  // the wall closed
  std::string err;
  auto p = s.make(kParams, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(0.7, 0.6, 0.0, 0.3));
  EXPECT_TRUE(p->failed());
  EXPECT_TRUE(p->complete());
  ASSERT_EQ(s.log.errors.size(), 1u);
  EXPECT_NE(s.log.errors[0].find("cannot be reached"), std::string::npos) << s.log.errors[0];
  EXPECT_NE(s.log.errors[0].find("holding the current pose"), std::string::npos);
  EXPECT_EQ(s.log.errors[0].find('\n'), std::string::npos);
  EXPECT_EQ(p->status(), s.log.errors[0]);
  std::string why;
  EXPECT_TRUE(p->mission_failed(&why));
  EXPECT_EQ(why, p->status());
  EXPECT_NEAR(r.goal.position[0], 0.7, 1e-9);
  EXPECT_NEAR(r.goal.position[1], 0.6, 1e-9);
  EXPECT_NEAR(r.goal.yaw(), 0.3, 1e-9);
  ASSERT_EQ(r.path_size, 1);
  EXPECT_NEAR(r.path[0].position[0], 0.7, 1e-9);
  // Held: later cycles keep the pose and report nothing more.
  p->update(at(0.9, 0.6, 1.0));
  EXPECT_NEAR(r.goal.position[0], 0.7, 1e-9);
  EXPECT_EQ(s.log.errors.size(), 1u);
}

TEST(GlobalPlanner, GoalInsideAnObstacleIsUnreachable) {
  World s;
  s.mission.goals = {MissionGoal{{2.05, 1.0, 0.0}, false, 0.0}};  // on the wall
  std::string err;
  auto p = s.make(kParams, &err);
  ASSERT_TRUE(p) << err;
  p->update(at(0.5, 0.5));
  EXPECT_TRUE(p->failed());
  ASSERT_EQ(s.log.errors.size(), 1u);
  EXPECT_NE(s.log.errors[0].find("goal"), std::string::npos);
}

TEST(GlobalPlanner, AnExhaustedBudgetHoldsThePoseWithoutFailingAndTriesAgain) {
  World s;
  Params params = kParams;
  params["max_expansions"] = std::int64_t{10};
  params["replan_period"] = 1.0;
  std::string err;
  auto p = s.make(params, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(0.5, 0.5));
  EXPECT_FALSE(p->failed());
  EXPECT_FALSE(p->complete());
  EXPECT_NE(p->status().find("budget"), std::string::npos) << p->status();
  EXPECT_EQ(r.path_size, 1);
  EXPECT_TRUE(s.log.errors.empty());
  p->update(at(0.5, 0.5, 0.5));
  EXPECT_EQ(p->plans(), 1);
  p->update(at(0.5, 0.5, 1.1));
  EXPECT_EQ(p->plans(), 2);
}

TEST(GlobalPlanner, ReachedGoalsAdvanceThenCompleteAndAnExternalGoalReplaces) {
  World s;
  s.mission.goals = {MissionGoal{{1.0, 0.5, 0.0}, false, 0.0}, MissionGoal{{1.0, 2.0, 0.0}, true, 1.0}};
  std::string err;
  auto p = s.make(kParams, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(0.5, 0.5));
  EXPECT_EQ(r.goal_index, 0);
  p->update(at(0.95, 0.5, 1.0));
  EXPECT_EQ(r.goal_index, 1);
  EXPECT_TRUE(r.goal_orientation);
  EXPECT_EQ(p->plans(), 2);
  EXPECT_NEAR(r.path[r.path_size - 1].yaw(), 1.0, 1e-9);
  p->update(at(1.0, 1.95, 2.0, 0.2));  // within the distance, not the heading
  EXPECT_FALSE(p->complete());
  p->update(at(1.0, 1.95, 2.1, 0.95));
  EXPECT_TRUE(p->complete());
  EXPECT_FALSE(p->failed());
  std::string why;
  ASSERT_TRUE(p->set_goal(Pose::from_yaw({3.5, 2.8, 0.0}, 0.0), &why)) << why;
  EXPECT_FALSE(p->complete());
  p->update(at(1.0, 1.95, 3.0));
  EXPECT_NEAR(r.path[r.path_size - 1].position[0], 3.5, 1e-9);
  EXPECT_EQ(r.goal_count, 1);
  expect_clear_path(*p, r);
}



// ---- hybrid_astar -------------------------------------------------------------

// A 12 m x 8 m yard-and-bay world as config/maps/parking_bay.yaml (0.1 m cells): the
// bay (y 3.0 .. 4.6, x 6 .. 11) is narrower than the car's turning circle.
struct Bay {
  VoxelGrid map;
  MissionSpec mission;
  Lines log;
  InitContext ctx;
  Bay(double sx, double sy, double syaw, double gx, double gy, double gyaw) {
    GridGeometry g;
    g.size = {120, 80, 1};
    g.resolution = {0.1, 0.1, 1.0};
    map.reset(g, Cell::kFree);
    for (int iy = 0; iy < 80; ++iy)
      for (int ix = 0; ix < 120; ++ix) {
        const double x = (ix + 0.5) * 0.1, y = (iy + 0.5) * 0.1;
        const bool wall = x < 0.2 || y < 0.2 || x > 11.8 || y > 7.8;
        const bool solid = x >= 6.0 && !(y >= 3.0 && y <= 4.6 && x <= 11.0);
        if (wall || solid) map.set(ix, iy, 0, Cell::kOccupied);
      }
    mission.start_position = {sx, sy, 0.0};
    mission.start_yaw = syaw;
    mission.goals = {MissionGoal{{gx, gy, 0.0}, true, gyaw}};
    mission.goal_tolerance = 0.3;
    mission.yaw_tolerance = 0.3;
    mission.max_speed = 0.8;
    ctx.map = &map;
    ctx.mission = &mission;
    ctx.logger = &log;
    ctx.instance = "reference";
  }
  std::unique_ptr<GlobalPlanner> make(const Params& params, std::string* error) {
    World w;  // the parameter plumbing of World::make on this map
    w.ctx = ctx;
    return w.make(params, error);
  }
};

const Params kHybrid = {{"algorithm", std::string("hybrid_astar")}, {"min_turning_radius", 0.9},
                        {"inflation_radius", 0.6}, {"cost_scaling_factor", 5.0}, {"inscribed_radius", 0.25},
                        {"max_expansions", 300000}};

// The path of a car: every pose off the inscribed zone, consecutive poses of one
// direction no more curved than the turning radius, the heading along (forwards)
// or against (backwards) the direction of travel.
void expect_drivable(const GlobalPlanner& p, double radius) {
  const std::vector<Pose>& path = p.full_path();
  const std::vector<int>& dir = p.directions();
  ASSERT_EQ(path.size(), dir.size());
  for (std::size_t i = 0; i < path.size(); ++i)
    EXPECT_LT(p.costmap().at_world(path[i].position[0], path[i].position[1]),
              costmap2d::INSCRIBED_INFLATED_OBSTACLE)
        << "pose " << i;
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    const double dx = path[i].position[0] - path[i - 1].position[0];
    const double dy = path[i].position[1] - path[i - 1].position[1];
    const double ds = std::hypot(dx, dy);
    ASSERT_GT(ds, 1e-6) << "pose " << i;
    const double travel = std::atan2(dy, dx) + (dir[i] < 0 ? M_PI : 0.0);
    EXPECT_LT(std::abs(std::remainder(travel - path[i].yaw(), 2 * M_PI)), 0.2) << "pose " << i;
    const double dth = std::abs(std::remainder(path[i].yaw() - path[i - 1].yaw(), 2 * M_PI));
    EXPECT_LE(dth, 1.01 * ds / radius) << "pose " << i;
  }
}

double reverse_length(const GlobalPlanner& p) {
  const std::vector<Pose>& path = p.full_path();
  double s = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i)
    if (p.directions()[i] < 0)
      s += std::hypot(path[i].position[0] - path[i - 1].position[0], path[i].position[1] - path[i - 1].position[1]);
  return s;
}

TEST(GlobalPlannerHybrid, ParkingFacingOutOfANarrowBayNeedsAReverseSegment) {
  // Started facing into the bay, the goal at its end facing out.
  Bay s(3.0, 3.8, 0.0, 10.0, 3.8, M_PI);
  std::string err;
  auto p = s.make(kHybrid, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(3.0, 3.8, 0.0, 0.0));
  ASSERT_FALSE(p->failed()) << p->status();
  expect_drivable(*p, 0.9);
  const std::vector<Pose>& path = p->full_path();
  EXPECT_GE(p->segment_count(), 2);
  // Inside the bay (x > 6.5) the car moves backwards only.
  for (std::size_t i = 1; i < path.size(); ++i) {
    if (path[i].position[0] > 6.5) EXPECT_EQ(p->directions()[i], -1) << "pose " << i;
  }
  EXPECT_GT(reverse_length(*p), 3.5);
  EXPECT_NEAR(path.back().position[0], 10.0, 1e-9);
  EXPECT_NEAR(std::abs(path.back().yaw()), M_PI, 1e-6);
  // Without inversion enforcement the whole path is published.
  EXPECT_EQ(r.path_size, static_cast<int>(path.size()));
}

TEST(GlobalPlannerHybrid, ForwardOnlyCannotParkFacingOutAndSaysSo) {
  Bay s(3.0, 3.8, 0.0, 10.0, 3.8, M_PI);
  Params params = kHybrid;
  params["allow_reverse"] = false;
  std::string err;
  auto p = s.make(params, &err);
  ASSERT_TRUE(p) << err;
  p->update(at(3.0, 3.8, 0.0, 0.0));
  EXPECT_TRUE(p->failed());
  EXPECT_NE(p->status().find("hybrid A* searched every pose"), std::string::npos) << p->status();
  ASSERT_EQ(s.log.errors.size(), 1u);
}

TEST(GlobalPlannerHybrid, EnforcedInversionPublishesOneSegmentAtATime) {
  Bay s(3.0, 3.8, 0.0, 10.0, 3.8, M_PI);
  Params params = kHybrid;
  params["enforce_path_inversion"] = true;
  std::string err;
  auto p = s.make(params, &err);
  ASSERT_TRUE(p) << err;
  const Reference& r = p->update(at(3.0, 3.8, 0.0, 0.0));
  ASSERT_GE(p->segment_count(), 2);
  const std::vector<Pose>& path = p->full_path();
  EXPECT_EQ(p->segment(), 0);
  ASSERT_LT(r.path_size, static_cast<int>(path.size()));
  // The published segment runs in one direction and ends at the cusp.
  const Pose cusp = r.path[r.path_size - 1];
  const int d0 = p->directions()[1];
  for (int i = 1; i < r.path_size; ++i) EXPECT_EQ(p->directions()[static_cast<std::size_t>(i)], d0);
  EXPECT_NE(p->directions()[static_cast<std::size_t>(r.path_size)], d0);
  const std::uint64_t v = r.path_version;
  // Near the cusp but facing 90 degrees off: still the first segment.
  p->update(at(cusp.position[0] + 0.05, cusp.position[1], 1.0, cusp.yaw() + M_PI / 2));
  EXPECT_EQ(p->segment(), 0);
  EXPECT_EQ(r.path_version, v);
  // At the cusp: the next segment, which starts there.
  p->update(at(cusp.position[0] + 0.05, cusp.position[1], 2.0, cusp.yaw() + 0.1));
  EXPECT_EQ(p->segment(), 1);
  EXPECT_GT(r.path_version, v);
  EXPECT_NEAR(r.path[0].position[0], cusp.position[0], 1e-12);
  EXPECT_NEAR(r.path[0].position[1], cusp.position[1], 1e-12);
  EXPECT_EQ(p->plans(), 1);
}

}  // namespace
