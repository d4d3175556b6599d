// MissionTracker (goal switching, yaw, landing) and MissionProgress (BOARR completion).
#include <gtest/gtest.h>

#include <cmath>

#include "mppi/mission.hpp"

namespace {

mppi::MissionSpec two_goals() {
  mppi::MissionSpec s;
  s.start_position = {0, 0, 1};
  s.goals = {{10, 0, 1}, {10, 10, 1}};
  s.goal_tolerance = 1.0;
  s.land = true;
  s.landing_height = 0.0;
  s.landed_tolerance = 0.15;
  return s;
}

TEST(MissionTracker, StartsOnFirstGoalWithNextGoal) {
  mppi::MissionTracker t(two_goals());
  EXPECT_EQ(t.goal_index(), 0);
  EXPECT_EQ(t.goal_count(), 2);
  EXPECT_DOUBLE_EQ(t.reference().position[0], 10.0);
  EXPECT_DOUBLE_EQ(t.reference().next_position[1], 10.0);
  EXPECT_FALSE(t.reference().landing);
  EXPECT_FALSE(t.complete());
}

TEST(MissionTracker, SwitchesWithinToleranceOnly) {
  mppi::MissionTracker t(two_goals());
  const double far[3] = {8.5, 0, 1};
  t.update(far);
  EXPECT_EQ(t.goal_index(), 0);
  const double near[3] = {9.2, 0.3, 1.2};
  const auto& r = t.update(near);
  EXPECT_EQ(t.goal_index(), 1);
  EXPECT_EQ(r.goal_index, 1);
  EXPECT_DOUBLE_EQ(r.position[1], 10.0);
  // last goal: next_position == position
  EXPECT_DOUBLE_EQ(r.next_position[0], r.position[0]);
  EXPECT_DOUBLE_EQ(r.next_position[1], r.position[1]);
}

TEST(MissionTracker, YawPointsToGoalAndHoldsWhenClose) {
  mppi::MissionTracker t(two_goals());
  const double p[3] = {0, 0, 1};
  EXPECT_NEAR(t.update(p).yaw, 0.0, 1e-12);
  const double q[3] = {10, -5, 1};  // goal 0 straight north of here
  EXPECT_NEAR(t.update(q).yaw, M_PI / 2, 1e-12);
  // 0.5 m from goal 0 horizontally but 2 m below: not reached, yaw held.
  const double r[3] = {9.6, 0.3, -1};
  EXPECT_NEAR(t.update(r).yaw, M_PI / 2, 1e-12);
  EXPECT_EQ(t.goal_index(), 0);
}

TEST(MissionTracker, FixedYawMode) {
  auto s = two_goals();
  s.yaw_mode = "fixed";
  s.start_yaw = 0.7;
  mppi::MissionTracker t(s);
  const double q[3] = {10, -5, 1};
  EXPECT_DOUBLE_EQ(t.update(q).yaw, 0.7);
}

TEST(MissionTracker, LandsAfterLastGoal) {
  mppi::MissionTracker t(two_goals());
  const double g0[3] = {10, 0, 1};
  const double g1[3] = {10, 9.5, 1};
  t.update(g0);
  const auto& r = t.update(g1);
  EXPECT_TRUE(r.landing);
  EXPECT_TRUE(t.landing());
  EXPECT_FALSE(t.complete());
  EXPECT_DOUBLE_EQ(r.position[0], 10.0);
  EXPECT_DOUBLE_EQ(r.position[1], 10.0);
  EXPECT_DOUBLE_EQ(r.position[2], 0.0);
  const double yaw_before = r.yaw;
  const double mid[3] = {10.2, 9.9, 0.5};
  t.update(mid);
  EXPECT_FALSE(t.complete());
  EXPECT_DOUBLE_EQ(t.reference().yaw, yaw_before);
  const double down[3] = {10.1, 10.0, 0.1};
  const double fast[3] = {0, 0, -1.0};
  t.update(down, fast);
  EXPECT_FALSE(t.complete()) << "still descending fast: not landed";
  const double slow[3] = {0, 0, -0.05};
  t.update(down, slow);
  EXPECT_TRUE(t.complete());
  EXPECT_EQ(t.goal_index(), 1);
}

TEST(MissionTracker, CompleteWithoutLanding) {
  auto s = two_goals();
  s.land = false;
  mppi::MissionTracker t(s);
  const double g0[3] = {10, 0, 1};
  const double g1[3] = {10, 10, 1};
  t.update(g0);
  EXPECT_FALSE(t.complete());
  t.update(g1);
  EXPECT_TRUE(t.complete());
  EXPECT_FALSE(t.reference().landing);
}

TEST(MissionTracker, CoincidentGoalsSwitchInOneCall) {
  auto s = two_goals();
  s.goals = {{5, 0, 1}, {5.2, 0, 1}, {20, 0, 1}};
  mppi::MissionTracker t(s);
  const double p[3] = {5.1, 0, 1};
  t.update(p);
  EXPECT_EQ(t.goal_index(), 2);
}

TEST(MissionTracker, OverrideGoalReplacesCurrentAndResumes) {
  auto s = two_goals();
  s.land = false;
  mppi::MissionTracker t(s);
  t.override_goal({3, 4, 2});
  EXPECT_EQ(t.goal_index(), 0);
  EXPECT_DOUBLE_EQ(t.reference().position[0], 3.0);
  EXPECT_DOUBLE_EQ(t.reference().next_position[1], 10.0) << "the later goals stay";
  const double p[3] = {3, 4, 2};
  t.update(p);
  EXPECT_EQ(t.goal_index(), 1);
  const double g1[3] = {10, 10, 1};
  t.update(g1);
  EXPECT_TRUE(t.complete());
  t.override_goal({0, 0, 1});
  EXPECT_FALSE(t.complete());
  EXPECT_DOUBLE_EQ(t.reference().position[0], 0.0);
  const double far[3] = {5, 5, 1};
  t.update(far);
  EXPECT_FALSE(t.complete());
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
// reference_integral: a vehicle held 2 m short of the goal (x 8, tolerance 1) sees the
// reference move past the goal by k * 2 m per update, up to the limit; off by default.
TEST(MissionTracker, ReferenceIntegralShiftsTheReferenceAndIsBounded) {
  mppi::MissionSpec s = two_goals();
  {
    mppi::MissionTracker t(s);
    const double held[3] = {8, 0, 1};
    for (int i = 0; i < 100; ++i) t.update(held);
    EXPECT_DOUBLE_EQ(t.reference().position[0], 10.0);  // off: the goal itself
  }
  s.reference_integral = 0.01;
  s.reference_integral_limit = 1.5;
  mppi::MissionTracker t(s);
  const double held[3] = {8, 0.5, 1};
  t.update(held);
  EXPECT_NEAR(t.reference().position[0], 10.0 + 0.02, 1e-12);
  EXPECT_NEAR(t.reference().position[1], 0.0 - 0.005, 1e-12);
  for (int i = 0; i < 10; ++i) t.update(held);
  EXPECT_NEAR(t.reference().position[0], 10.0 + 11 * 0.02, 1e-9);
  for (int i = 0; i < 1000; ++i) t.update(held);
  EXPECT_NEAR(t.reference().position[0], 11.5, 1e-12);  // clamped
  EXPECT_NEAR(t.reference().position[1], -1.5, 1e-12);
  EXPECT_EQ(t.goal_index(), 0);  // reaching is judged against the goal, not the reference
  const double at_goal[3] = {9.6, 0, 1};
  t.update(at_goal);
  EXPECT_EQ(t.goal_index(), 1);
}
}  // namespace
