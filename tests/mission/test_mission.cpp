// The goal_sequence reference provider (goal switching, yaw rules, landing,
// goals with a heading, external goals), the path provider (progress along a
// path, lookahead, completion) and MissionProgress (BOARR completion).
#include <gtest/gtest.h>

#include <cmath>

#include "goal_sequence.hpp"
#include "mppi/mission.hpp"
#include "mppi/world/progress.hpp"
#include "path_follower.hpp"

namespace {

using mppi::plugins::GoalSequence;
using mppi::plugins::GoalSequenceOptions;

mppi::MissionGoal goal(double x, double y, double z) {
  mppi::MissionGoal g;
  g.position = {x, y, z};
  return g;
}

mppi::MissionSpec two_goals() {
  mppi::MissionSpec s;
  s.start_position = {0, 0, 1};
  s.goals = {goal(10, 0, 1), goal(10, 10, 1)};
  s.goal_tolerance = 1.0;
  return s;
}

GoalSequenceOptions landing() {
  GoalSequenceOptions o;
  o.land = true;
  o.landing_height = 0.0;
  o.landed_tolerance = 0.15;
  return o;
}

mppi::Pose at(double x, double y, double z, double yaw = 0.0) { return mppi::Pose::from_yaw({x, y, z}, yaw); }

float ext(const mppi::Reference& r, int i) { return r.extension[static_cast<std::size_t>(i)]; }

TEST(GoalSequence, StartsOnFirstGoal) {
  GoalSequence t(two_goals(), landing());
  EXPECT_EQ(t.goal_index(), 0);
  EXPECT_EQ(t.goal_count(), 2);
  EXPECT_EQ(t.reference().goal_count, 2);
  EXPECT_DOUBLE_EQ(t.reference().goal.position[0], 10.0);
  EXPECT_EQ(ext(t.reference(), GoalSequence::kLanding), 0.f);
  EXPECT_EQ(ext(t.reference(), GoalSequence::kLandAtEnd), 1.f);
  EXPECT_FALSE(t.complete());
  EXPECT_EQ(GoalSequence::extension_names()[GoalSequence::kLanding], "landing");
}

TEST(GoalSequence, SwitchesWithinToleranceOnly) {
  GoalSequence t(two_goals(), landing());
  t.update(at(8.5, 0, 1));
  EXPECT_EQ(t.goal_index(), 0);
  const auto& r = t.update(at(9.2, 0.3, 1.2));
  EXPECT_EQ(t.goal_index(), 1);
  EXPECT_EQ(r.goal_index, 1);
  EXPECT_DOUBLE_EQ(r.goal.position[1], 10.0);
}

TEST(GoalSequence, YawPointsToGoalAndHoldsWhenClose) {
  GoalSequence t(two_goals(), landing());
  EXPECT_NEAR(t.update(at(0, 0, 1)).goal.yaw(), 0.0, 1e-12);
  EXPECT_NEAR(t.update(at(10, -5, 1)).goal.yaw(), M_PI / 2, 1e-12);  // goal 0 straight north of here
  // 0.5 m from goal 0 horizontally but 2 m below: not reached, yaw held.
  EXPECT_NEAR(t.update(at(9.6, 0.3, -1)).goal.yaw(), M_PI / 2, 1e-12);
  EXPECT_EQ(t.goal_index(), 0);
}

TEST(GoalSequence, FixedYawMode) {
  auto s = two_goals();
  s.start_yaw = 0.7;
  GoalSequenceOptions o = landing();
  o.yaw_mode = mppi::plugins::YawMode::kFixed;
  GoalSequence t(s, o);
  EXPECT_NEAR(t.update(at(10, -5, 1)).goal.yaw(), 0.7, 1e-12);
}

TEST(GoalSequence, LandsAfterLastGoal) {
  GoalSequence t(two_goals(), landing());
  t.update(at(10, 0, 1));
  const auto& r = t.update(at(10, 9.5, 1));
  EXPECT_EQ(ext(r, GoalSequence::kLanding), 1.f);
  EXPECT_TRUE(t.landing());
  EXPECT_FALSE(t.complete());
  EXPECT_DOUBLE_EQ(r.goal.position[0], 10.0);
  EXPECT_DOUBLE_EQ(r.goal.position[1], 10.0);
  EXPECT_DOUBLE_EQ(r.goal.position[2], 0.0);
  const double yaw_before = r.goal.yaw();
  t.update(at(10.2, 9.9, 0.5));
  EXPECT_FALSE(t.complete());
  EXPECT_DOUBLE_EQ(t.reference().goal.yaw(), yaw_before);
  const double fast[3] = {0, 0, -1.0};
  t.update(at(10.1, 10.0, 0.1), fast);
  EXPECT_FALSE(t.complete()) << "still descending fast: not landed";
  const double slow[3] = {0, 0, -0.05};
  t.update(at(10.1, 10.0, 0.1), slow);
  EXPECT_TRUE(t.complete());
  EXPECT_EQ(t.goal_index(), 1);
}

TEST(GoalSequence, CompleteWithoutLanding) {
  GoalSequence t(two_goals(), GoalSequenceOptions{});
  t.update(at(10, 0, 1));
  EXPECT_FALSE(t.complete());
  t.update(at(10, 10, 1));
  EXPECT_TRUE(t.complete());
  EXPECT_EQ(ext(t.reference(), GoalSequence::kLanding), 0.f);
  EXPECT_EQ(ext(t.reference(), GoalSequence::kLandAtEnd), 0.f);
}

TEST(GoalSequence, CoincidentGoalsSwitchInOneCall) {
  auto s = two_goals();
  s.goals = {goal(5, 0, 1), goal(5.2, 0, 1), goal(20, 0, 1)};
  GoalSequence t(s, landing());
  t.update(at(5.1, 0, 1));
  EXPECT_EQ(t.goal_index(), 2);
}

TEST(GoalSequence, GoalWithYawNeedsTheHeadingToo) {
  mppi::MissionSpec s;
  mppi::MissionGoal g = goal(4, 0, 0);
  g.has_yaw = true;
  g.yaw = M_PI / 2;
  s.goals = {g};
  s.goal_tolerance = 0.3;
  s.yaw_tolerance = 0.2;
  GoalSequenceOptions o;
  o.yaw_mode = mppi::plugins::YawMode::kGoal;
  GoalSequence t(s, o);
  EXPECT_TRUE(t.reference().goal_orientation);
  EXPECT_NEAR(t.reference().goal.yaw(), M_PI / 2, 1e-12) << "the goal's own heading";
  t.update(at(4, 0, 0, 0.0));
  EXPECT_FALSE(t.complete()) << "in position but facing east";
  t.update(at(4, 0, 0, M_PI / 2 - 0.1));
  EXPECT_TRUE(t.complete());
}

TEST(GoalSequence, ExternalGoalReplacesTheSequenceAndHolds) {
  GoalSequence t(two_goals(), landing());
  const double yaw = t.update(at(0, 0, 1)).goal.yaw();
  t.set_goal(at(3, 4, 2));
  EXPECT_DOUBLE_EQ(t.reference().goal.position[0], 3.0);
  EXPECT_NEAR(t.reference().goal.yaw(), yaw, 1e-12) << "the heading held so far stays";
  t.update(at(3, 4, 2));
  EXPECT_FALSE(t.complete()) << "held at the external goal";
  EXPECT_EQ(ext(t.reference(), GoalSequence::kLanding), 0.f) << "no landing leg at an external goal";
  EXPECT_DOUBLE_EQ(t.reference().goal.position[1], 4.0);
}

TEST(GoalSequence, IntegralActionMovesTheGoalAgainstAnOffset) {
  GoalSequenceOptions o;
  o.reference_integral = 0.1;
  o.reference_integral_limit = 0.5;
  GoalSequence t(two_goals(), o);
  for (int i = 0; i < 100; ++i) t.update(at(9.0, 0, 1));  // stuck 1 m short of goal 0 (tolerance 1)
  EXPECT_NEAR(t.reference().goal.position[0], 10.5, 1e-9) << "offset clamped at the limit";
}

// ---- path provider

std::vector<mppi::Pose> straight(int n, double step) {
  std::vector<mppi::Pose> p;
  for (int i = 0; i < n; ++i) p.push_back(at(i * step, 0, 0));
  return p;
}

mppi::ReferenceInput pose_input(double x, double y) {
  mppi::ReferenceInput in;
  in.pose = at(x, y, 0);
  return in;
}

TEST(PathProvider, GoalLiesLookaheadAlongThePath) {
  mppi::plugins::PathProvider p;
  p.configure(straight(11, 1.0), 2.0, 0.3, 1.0);
  const auto& r = p.update(pose_input(3.2, 0.4));
  EXPECT_DOUBLE_EQ(r.goal.position[0], 5.0);
  EXPECT_EQ(r.path_size, 11);
  EXPECT_EQ(r.extension[mppi::plugins::PathProvider::kPathIndex], 3.f);
  EXPECT_NEAR(r.extension[mppi::plugins::PathProvider::kPathProgress], 0.3f, 1e-6);
  EXPECT_FALSE(p.complete());
}

TEST(PathProvider, NeverGoesBackAlongThePath) {
  mppi::plugins::PathProvider p;
  p.configure(straight(11, 1.0), 0.0, 0.3, 1.0);
  p.update(pose_input(6.0, 0.0));
  const auto& r = p.update(pose_input(1.0, 0.0));  // jumped back: the nearest pose stays at 6
  EXPECT_EQ(r.extension[mppi::plugins::PathProvider::kPathIndex], 6.f);
}

TEST(PathProvider, CompletesAtTheEndAndTakesANewPath) {
  mppi::plugins::PathProvider p;
  p.configure(straight(5, 1.0), 1.0, 0.3, 1.0);
  p.update(pose_input(4.1, 0.0));
  EXPECT_TRUE(p.complete());
  const std::uint64_t v = p.current().path_version;
  std::string why;
  ASSERT_TRUE(p.set_path({at(4, 0, 0), at(4, 3, 0)}, &why)) << why;
  EXPECT_FALSE(p.complete());
  EXPECT_NE(p.current().path_version, v);
  EXPECT_DOUBLE_EQ(p.current().path[1].position[1], 3.0);
  EXPECT_FALSE(p.set_path({}, &why));
}

TEST(PathProvider, PathFileErrorsNameTheLine) {
  const std::string f = testing::TempDir() + "/bad_path.txt";
  {
    FILE* o = std::fopen(f.c_str(), "w");
    std::fputs("# x y\n0 0\n1 zero\n", o);
    std::fclose(o);
  }
  std::vector<mppi::Pose> out;
  std::string why;
  EXPECT_FALSE(mppi::plugins::read_path_file(f, &out, &why));
  EXPECT_NE(why.find("bad_path.txt:3: 'zero' is not a number"), std::string::npos) << why;
}

TEST(MissionProgress, HalfOfFirstLeg) {
  auto s = two_goals();  // legs of 10 m and 10 m
  mppi::MissionProgress p(s);
  const double a[3] = {5, 0, 1};
  p.add(a);
  EXPECT_NEAR(p.percent(), 25.0, 1e-9);
  EXPECT_EQ(p.goals_reached(), 0);
  // going back does not lose progress; lateral offset does not add any
  const double b[3] = {2, 3, 1};
  p.add(b);
  EXPECT_NEAR(p.percent(), 25.0, 1e-9);
}

TEST(MissionProgress, LegsAccumulateAndReach100) {
  mppi::MissionProgress p(two_goals());
  const double g0[3] = {9.5, 0, 1};
  p.add(g0);
  EXPECT_EQ(p.goals_reached(), 1);
  EXPECT_NEAR(p.percent(), 50.0, 1e-9);  // finished leg counts fully
  const double half[3] = {10, 5, 1};
  p.add(half);
  EXPECT_NEAR(p.percent(), 75.0, 1e-9);
  const double beyond[3] = {10, 30, 1};  // past the goal, 20 m away from it: no progress
  p.add(beyond);
  EXPECT_NEAR(p.percent(), 75.0, 1e-9);
  EXPECT_FALSE(p.all_reached()) << "passing the goal far away is not reaching it";
  const double beside[3] = {11.5, 10, 1};  // 1.5 m beside G2 (tolerance 1): 8.5 m of leg 2
  p.add(beside);
  EXPECT_NEAR(p.percent(), 50.0 + 100.0 * 8.5 / 20.0, 1e-9);
  EXPECT_LT(p.percent(), 100.0) << "a stall beside an unreached goal is not a complete mission";
  const double g1[3] = {10, 10.4, 1.3};
  p.add(g1);
  EXPECT_TRUE(p.all_reached());
  EXPECT_DOUBLE_EQ(p.percent(), 100.0);
}

TEST(MissionProgress, ProgressOnLaterLegOnlyAfterReachingEarlierGoal) {
  mppi::MissionProgress p(two_goals());
  // Standing on leg 2's midpoint without having reached G1 counts what was
  // closed towards G1 (5 m of its 10: 5 m away from it) and nothing of leg 2.
  const double half2[3] = {10, 5, 1};
  p.add(half2);
  EXPECT_NEAR(p.percent(), 25.0, 1e-9);
  EXPECT_EQ(p.goals_reached(), 0);
}

}  // namespace

namespace {
}  // namespace
