// The ground critics against hand-computed values: small batches of lanes
// with known states and controls, the threshold and power behaviour, the path
// critics on a straight and an L-shaped path, and the init and parameter
// errors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "critic_test_util.hpp"

namespace {

using namespace mppi;
using namespace mppi::plugins;
using ground_test::Batch;
using ground_test::Params;
using ground_test::PlanarTestModel;
using ground_test::lane_sums;
using ground_test::make_critic;
using ground_test::step_costs;

constexpr float kPi = 3.14159265358979f;
constexpr int kVehX = 0, kVehY = 1, kVehYaw = 2;

InitContext context(const Dynamics& d, int T, double dt, bool vehicle_ext = true) {
  InitContext c;
  c.dynamics = &d;
  c.horizon = T;
  c.dt = dt;
  if (vehicle_ext) c.reference_extensions = {"vehicle_x", "vehicle_y", "vehicle_yaw"};
  return c;
}

Reference at(double vx, double vy, double vyaw, double gx, double gy, double gyaw = 0.0) {
  Reference r;
  r.goal = Pose::from_yaw({gx, gy, 0.0}, gyaw);
  r.extension[kVehX] = static_cast<float>(vx);
  r.extension[kVehY] = static_cast<float>(vy);
  r.extension[kVehYaw] = static_cast<float>(vyaw);
  r.speed_limit = 1.1;  // the furthest pose: 1.1 m/s over the horizon (off the poses' spacing)
  return r;
}

template <class C>
std::unique_ptr<C> make(const Params& p, const InitContext& ctx) {
  std::string err;
  auto c = make_critic<C>(p, ctx, &err);
  EXPECT_NE(c, nullptr) << err;
  return c;
}

template <class C>
std::string init_error(const Params& p, const InitContext& ctx) {
  std::string err;
  auto c = make_critic<C>(p, ctx, &err);
  EXPECT_EQ(c, nullptr);
  return err;
}

// ---- constraint ---------------------------------------------------------------

TEST(GroundCritics, ConstraintPenalisesSpeedsOutsideTheLimitsTimesDt) {
  PlanarTestModel diff;
  const int T = 3;
  auto c = make<ConstraintCritic>({}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 4);
  for (int t = 0; t < T; ++t) {
    b.U(t, 0, 0) = 0.7f;   // 0.2 above vx_max 0.5
    b.U(t, 0, 1) = -0.5f;  // 0.15 below vx_min -0.35
    b.U(t, 0, 2) = 0.3f;   // inside
    b.U(t, 0, 3) = 0.3f;
    b.U(t, 1, 3) = -2.5f;  // |wz| 0.6 above wz_max 1.9
  }
  const auto s = step_costs(*c, b);
  EXPECT_NEAR(s[0], 4.0 * 0.2 * 0.1, 1e-6);  // cost_weight 4 * excess * dt, per step
  const auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 4.0 * 0.2 * 0.1 * 3, 1e-5);
  EXPECT_NEAR(sum[1], 4.0 * 0.15 * 0.1 * 3, 1e-5);
  EXPECT_EQ(sum[2], 0.0);
  EXPECT_NEAR(sum[3], 4.0 * 0.6 * 0.1 * 3, 1e-5);
}

TEST(GroundCritics, ConstraintOmniAddsLateralExcessAndPowerActsOnTheWholeRollout) {
  PlanarTestModel omni(true);
  const int T = 4;
  auto c = make<ConstraintCritic>({{"cost_power", std::int64_t(2)}, {"vy_max", 0.5}}, context(omni, T, 0.1));
  Batch b(T, 3, 3, 2);
  b.U(0, 1, 0) = 0.8f;  // vy 0.3 above vy_max at one step only
  b.U(2, 1, 0) = -0.6f;  // and 0.1 at another
  b.U(1, 0, 1) = 0.6f;  // vx 0.1 above
  const auto s = step_costs(*c, b);
  // (4 * sum(excess * dt))^2 = (4 * 0.04)^2, split over the steps in proportion to their terms.
  const double A = 0.04, total = std::pow(4.0 * A, 2);
  EXPECT_NEAR(lane_sums(*c, b)[0], total, 1e-6);
  EXPECT_NEAR(s[0 * 2 + 0], total * 0.03 / A, 1e-6);
  EXPECT_NEAR(s[2 * 2 + 0], total * 0.01 / A, 1e-6);
  EXPECT_EQ(s[1 * 2 + 0], 0.f);
  EXPECT_NEAR(lane_sums(*c, b)[1], std::pow(4.0 * 0.01, 2), 1e-7);
}

// ---- goal -----------------------------------------------------------------------

TEST(GroundCritics, GoalIsTheMeanDistanceWithinTheThreshold) {
  PlanarTestModel diff;
  const int T = 4;
  auto c = make<GoalCritic>({}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 2);
  for (int t = 0; t < T; ++t) {
    b.pose(t, 0, 1.0f + 0.1f * t, 0.f, 0.f);  // distances 1.0, 0.9, 0.8, 0.7 to (2, 0)
    b.pose(t, 1, 2.f, 0.5f, 0.f);              // 0.5 at every step
  }
  c->set_reference(at(1.0, 0.0, 0.0, 2.0, 0.0));  // vehicle 1.0 from the goal: within 1.4
  EXPECT_EQ(c->gate_source(), ground::kGateHost);
  auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 5.0 * (1.0 + 0.9 + 0.8 + 0.7) / 4, 1e-5);
  EXPECT_NEAR(sum[1], 5.0 * 0.5, 1e-5);
  EXPECT_NEAR(step_costs(*c, b)[0], 5.0 * 1.0 / 4, 1e-6);
  c->set_reference(at(0.5, 0.0, 0.0, 2.0, 0.0));  // 1.5 away: off
  sum = lane_sums(*c, b);
  EXPECT_EQ(sum[0], 0.0);
  EXPECT_EQ(sum[1], 0.0);
}

TEST(GroundCritics, GoalPowerRaisesTheMeanTimesWeight) {
  PlanarTestModel diff;
  const int T = 2;
  auto c = make<GoalCritic>({{"cost_power", std::int64_t(3)}, {"cost_weight", 2.0}}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 1);
  b.pose(0, 0, 0.f, 0.f, 0.f);
  b.pose(1, 0, 0.f, 0.4f, 0.f);  // distances 0.6, 0.2 to (0, 0.6): mean 0.4
  c->set_reference(at(0.0, 0.0, 0.0, 0.0, 0.6));
  EXPECT_NEAR(lane_sums(*c, b)[0], std::pow(2.0 * 0.4, 3), 1e-6);
}

TEST(GroundCritics, GoalWithoutVehicleValuesGatesEachRolloutOnItsFirstPose) {
  PlanarTestModel diff;
  const int T = 2;
  auto c = make<GoalCritic>({{"threshold_to_consider", 1.0}}, context(diff, T, 0.1, false));
  Batch b(T, 3, 2, 2);
  b.pose(0, 0, 0.1f, 0.f, 0.f);  // first pose 0.9 from (1, 0): on
  b.pose(1, 0, 0.2f, 0.f, 0.f);
  b.pose(0, 1, -0.1f, 0.f, 0.f);  // 1.1: off
  b.pose(1, 1, 0.5f, 0.f, 0.f);
  c->set_reference(at(0, 0, 0, 1.0, 0.0));
  EXPECT_EQ(c->gate_source(), ground::kGateLane);
  const auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 5.0 * (0.9 + 0.8) / 2, 1e-5);
  EXPECT_EQ(sum[1], 0.0);
}

TEST(GroundCritics, GoalIsThePathsLastPoseAndPathIndexGatesOnTheRemainingLength) {
  PlanarTestModel diff;
  const int T = 1;
  InitContext ctx = context(diff, T, 0.1, false);
  ctx.reference_extensions = {"path_index"};
  auto c = make<GoalCritic>({}, ctx);
  const auto path = ground_test::polyline({{0, 0}, {1, 0}, {1, 1}}, 0.1);  // 2 m long
  Reference r;
  r.goal = Pose::from_yaw({5, 5, 0}, 0);  // a lookahead goal: not the one scored
  r.path = path.data();
  r.path_size = static_cast<int>(path.size());
  r.extension[0] = 8.f;  // at (0.8, 0): 1.2 m of path left, within 1.4
  c->set_reference(r);
  EXPECT_EQ(c->gate_source(), ground::kGateHost);
  Batch b(T, 3, 2, 1);
  b.pose(0, 0, 1.f, 0.5f, 0.f);
  EXPECT_NEAR(lane_sums(*c, b)[0], 5.0 * 0.5, 1e-5);
  r.extension[0] = 4.f;  // 1.6 m left: off
  c->set_reference(r);
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
}

// ---- goal_angle -------------------------------------------------------------------

TEST(GroundCritics, GoalAngleNeedsAGoalOrientationAndWrapsTheError) {
  PlanarTestModel diff;
  const int T = 2;
  auto c = make<GoalAngleCritic>({}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 2);
  b.pose(0, 0, 0.f, 0.f, 3.0f);   // goal heading -3.0: error 2pi - 6 = 0.2832
  b.pose(1, 0, 0.f, 0.f, -2.5f);  // error 0.5
  b.pose(0, 1, 0.f, 0.f, 0.14159265f);  // error pi - 0.14159 - ... (symmetric case below)
  b.pose(1, 1, 0.f, 0.f, 0.14159265f);
  Reference r = at(0.1, 0.0, 0.0, 0.0, 0.0, -3.0);
  c->set_reference(r);  // no goal orientation: off
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
  r.goal_orientation = true;
  c->set_reference(r);
  const double e0 = 2 * M_PI - 6.0;
  EXPECT_NEAR(lane_sums(*c, b)[0], 3.0 * (e0 + 0.5) / 2, 1e-5);
  const double e1 = std::fabs(std::remainder(-3.0 - 0.14159265, 2 * M_PI));
  EXPECT_NEAR(lane_sums(*c, b)[1], 3.0 * e1, 1e-5);
  // Outside threshold_to_consider (0.5): off.
  r.extension[kVehX] = 0.6f;
  c->set_reference(r);
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
  // Symmetric: the reverse heading counts too.
  auto s = make<GoalAngleCritic>({{"symmetric_yaw_tolerance", true}}, context(diff, T, 0.1));
  r.extension[kVehX] = 0.1f;
  s->set_reference(r);
  const double e1s = std::fabs(std::remainder(-3.0 + M_PI - 0.14159265, 2 * M_PI));
  EXPECT_NEAR(lane_sums(*s, b)[1], 3.0 * std::min(e1, e1s), 1e-5);
}

// ---- prefer_forward, twirling, velocity_deadband ------------------------------------

TEST(GroundCritics, PreferForwardIntegratesReverseSpeedAwayFromTheGoal) {
  PlanarTestModel diff;
  const int T = 4;
  auto c = make<PreferForwardCritic>({}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 2);
  for (int t = 0; t < T; ++t) {
    b.U(t, 0, 0) = -0.2f;
    b.U(t, 0, 1) = 0.3f;
  }
  c->set_reference(at(0, 0, 0, 3, 0));
  auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 5.0 * 0.2 * 0.1 * 4, 1e-6);
  EXPECT_EQ(sum[1], 0.0);
  c->set_reference(at(2.7, 0, 0, 3, 0));  // within 0.5 of the goal: off
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
}

TEST(GroundCritics, TwirlingIsTheMeanYawRateAwayFromTheGoal) {
  PlanarTestModel diff;
  const int T = 3;
  auto c = make<TwirlingCritic>({}, context(diff, T, 0.1));
  Batch b(T, 3, 2, 1);
  b.U(0, 1, 0) = 0.5f;
  b.U(1, 1, 0) = -1.0f;
  c->set_reference(at(0, 0, 0, 3, 0));
  EXPECT_NEAR(lane_sums(*c, b)[0], 10.0 * 1.5 / 3, 1e-5);
  c->set_reference(at(2.9, 0, 0, 3, 0));  // within xy_goal_tolerance 0.25
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
}

TEST(GroundCritics, VelocityDeadbandPenalisesSpeedsInsideTheBand) {
  PlanarTestModel diff, omni(true);
  const int T = 2;
  const Params p{{"deadband_velocities", std::vector<double>{0.05, 0.05, 0.1}}};
  auto c = make<VelocityDeadbandCritic>(p, context(diff, T, 0.1));
  Batch b(T, 3, 2, 2);
  for (int t = 0; t < T; ++t) {
    b.U(t, 0, 0) = 0.02f;  // 0.03 short in vx
    b.U(t, 1, 0) = -0.04f;  // 0.06 short in wz
    b.U(t, 0, 1) = 0.3f;
    b.U(t, 1, 1) = 0.5f;  // outside both bands
  }
  auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 35.0 * (0.03 + 0.06) * 0.1 * 2, 1e-5);
  EXPECT_EQ(sum[1], 0.0);
  auto o = make<VelocityDeadbandCritic>(p, context(omni, T, 0.1));
  Batch ob(T, 3, 3, 1);  // all zero: every band's full width
  EXPECT_NEAR(lane_sums(*o, ob)[0], 35.0 * (0.05 + 0.05 + 0.1) * 0.1 * 2, 1e-5);
}

TEST(GroundCritics, VelocitiesAreReadFromTheStateBeforeTheControl) {
  PlanarTestModel model(false, true);  // states x y theta vx wz, controls ax aw
  const int T = 2;
  auto c = make<TwirlingCritic>({}, context(model, T, 0.1));
  EXPECT_EQ(c->params().vsrc[2], ground::kFromState);
  EXPECT_EQ(c->params().vidx[2], 4);
  Batch b(T, 5, 2, 1);
  b.X(0, 4, 0) = 1.0f;
  b.U(0, 1, 0) = 7.0f;  // the acceleration: not a velocity
  c->set_reference(at(0, 0, 0, 3, 0));
  EXPECT_NEAR(lane_sums(*c, b)[0], 10.0 * 1.0 / 2, 1e-5);
}

// ---- path critics -------------------------------------------------------------------

struct PathRef {
  std::vector<Pose> poses;
  Reference ref;
  PathRef(std::vector<Pose> p, double vx, double vy, double vyaw) : poses(std::move(p)) {
    ref = at(vx, vy, vyaw, 0, 0);
    ref.path = poses.data();
    ref.path_size = static_cast<int>(poses.size());
    ref.path_version = 1;
    ref.goal = poses.back();
  }
};

TEST(GroundCritics, PathFollowPullsTheFinalPoseToThePoseAheadOfTheFurthest) {
  PlanarTestModel diff;
  const int T = 5;  // horizon 0.5 s at 1.1 m/s: the furthest pose is the first 0.55 m along
  auto c = make<PathFollowCritic>({}, context(diff, T, 0.1));
  PathRef straight(ground_test::polyline({{0, 0}, {5, 0}}, 0.1), 0.0, 0.0, 0.0);
  c->set_reference(straight.ref);
  EXPECT_NEAR(c->params().tx, 1.2f, 1e-5);  // pose 6 + offset_from_furthest 6
  EXPECT_NEAR(c->params().ty, 0.0f, 1e-6);
  Batch b(T, 3, 2, 1);
  b.pose(T - 1, 0, 0.5f, 0.2f, 0.f);
  const auto s = step_costs(*c, b);
  for (int t = 0; t < T - 1; ++t) EXPECT_EQ(s[t], 0.f);
  EXPECT_NEAR(s[T - 1], 5.0 * std::sqrt(0.7 * 0.7 + 0.2 * 0.2), 1e-5);
  // L-shaped path, vehicle at (0.8, 0) (pose 8): furthest pose 14 at (1, 0.4); the target 6
  // poses later is (1, 1) on the second leg.
  PathRef l(ground_test::polyline({{0, 0}, {1, 0}, {1, 2}}, 0.1), 0.8, 0.0, 0.0);
  l.ref.path_version = 2;  // another path: the critic copies it again
  c->set_reference(l.ref);
  EXPECT_NEAR(c->params().tx, 1.0f, 1e-5);
  EXPECT_NEAR(c->params().ty, 1.0f, 1e-5);
  EXPECT_NEAR(lane_sums(*c, b)[0], 5.0 * std::sqrt(0.5 * 0.5 + 0.8 * 0.8), 1e-5);
  // With offset_from_furthest 2 the target is pose 16, (1, 0.6), still on the second leg.
  auto near = make<PathFollowCritic>({{"offset_from_furthest", std::int64_t(2)}}, context(diff, T, 0.1));
  near->set_reference(l.ref);
  EXPECT_NEAR(near->params().tx, 1.0f, 1e-5);
  EXPECT_NEAR(near->params().ty, 0.6f, 1e-5);
  // Within threshold_to_consider (1.4) of the end: off.
  l.ref.extension[kVehX] = 1.0f;
  l.ref.extension[kVehY] = 1.0f;
  c->set_reference(l.ref);
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
}

TEST(GroundCritics, PathAlignOnAStraightPathIsTheMeanOffset) {
  PlanarTestModel diff;
  const int T = 9;  // samples at steps 4 and 8 (trajectory_point_step 4)
  auto c = make<PathAlignCritic>({{"offset_from_furthest", std::int64_t(2)}}, context(diff, T, 0.1));
  PathRef straight(ground_test::polyline({{0, 0}, {5, 0}}, 0.1), 0.0, 0.0, 0.0);
  c->set_reference(straight.ref);
  Batch b(T, 3, 2, 1);
  for (int t = 0; t < T; ++t) b.pose(t, 0, 0.1f * t, 0.1f, 0.f);  // parallel, 0.1 m off
  const auto s = step_costs(*c, b);
  EXPECT_NEAR(s[4], 10.0 * 0.1 / 2, 1e-5);
  EXPECT_NEAR(s[8], 10.0 * 0.1 / 2, 1e-5);
  EXPECT_NEAR(lane_sums(*c, b)[0], 10.0 * 0.1, 1e-5);
  // With the headings: 0.3 rad off the path's heading adds to each point's distance.
  auto o = make<PathAlignCritic>({{"offset_from_furthest", std::int64_t(2)}, {"use_path_orientations", true}},
                                 context(diff, T, 0.1));
  o->set_reference(straight.ref);
  for (int t = 0; t < T; ++t) b.X(t, 2, 0) = 0.3f;
  EXPECT_NEAR(lane_sums(*o, b)[0], 10.0 * std::sqrt(0.01 + 0.09), 1e-5);
  // Trajectories that do not reach offset_from_furthest poses along: off.
  auto far = make<PathAlignCritic>({{"offset_from_furthest", std::int64_t(50)}}, context(diff, T, 0.1));
  far->set_reference(straight.ref);
  EXPECT_EQ(lane_sums(*far, b)[0], 0.0);
}

TEST(GroundCritics, PathAlignOnAnLShapedPathMatchesArcLengths) {
  PlanarTestModel diff;
  const int T = 3;
  auto c = make<PathAlignCritic>({{"offset_from_furthest", std::int64_t(1)}, {"trajectory_point_step", std::int64_t(1)}},
                                 context(diff, T, 0.1));
  PathRef l(ground_test::polyline({{0, 0}, {1, 0}, {1, 1}}, 0.1), 0.6, 0.0, 0.0);  // from pose 6
  c->set_reference(l.ref);
  EXPECT_EQ(c->params().path_start, 6);
  Batch b(T, 3, 2, 2);
  // Lane 0 cuts the corner: 0.316 m travelled -> pose 9 (0.9, 0), 0.1 away; 0.540 m -> pose 11 (1, 0.1), 0.2 away.
  b.pose(0, 0, 0.6f, 0.f, 0.f);
  b.pose(1, 0, 0.9f, 0.1f, 0.f);
  b.pose(2, 0, 1.0f, 0.3f, 0.f);
  // Lane 1 follows the path round the corner.
  b.pose(0, 1, 0.6f, 0.f, 0.f);
  b.pose(1, 1, 1.0f, 0.f, 0.f);
  b.pose(2, 1, 1.0f, 0.2f, 0.f);
  const auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 10.0 * (0.1 + 0.2) / 2, 1e-4);
  EXPECT_NEAR(sum[1], 0.0, 1e-5);
}

// A model with a command delay predicts x_1 the delay's travel ahead of the vehicle: the walk
// along the path then starts at the vehicle's path pose, so a trajectory on the path costs nothing.
TEST(GroundCritics, PathAlignWithACommandDelayModelCountsTheArcFromTheVehicle) {
  const int T = 9;  // samples at steps 4 and 8
  PathRef straight(ground_test::polyline({{0, 0}, {5, 0}}, 0.1), 0.0, 0.0, 0.0);
  for (const bool delay : {false, true}) {
    SCOPED_TRACE(delay ? "delay_pending" : "no delay");
    PlanarTestModel model(false, false, true, delay);
    auto c = make<PathAlignCritic>({{"offset_from_furthest", std::int64_t(2)}}, context(model, T, 0.1));
    EXPECT_EQ(c->params().walk_from_path, delay ? 1 : 0);
    c->set_reference(straight.ref);
    Batch b(T, delay ? 4 : 3, 2, 1);
    for (int t = 0; t < T; ++t) b.pose(t, 0, 0.5f + 0.1f * t, 0.f, 0.f);  // on the path, x_1 0.5 m ahead
    // Without the delay element each point is matched with the pose 0.5 m behind it.
    EXPECT_NEAR(lane_sums(*c, b)[0], delay ? 0.0 : 10.0 * 0.5, 1e-4);
  }
}

TEST(GroundCritics, PathAngleScoresTheBearingToThePoseAheadWhenFarOff) {
  PlanarTestModel diff;
  const int T = 2;
  PathRef straight(ground_test::polyline({{0, 0}, {5, 0}}, 0.1), 0.0, 0.0, kPi / 2);  // facing +y
  auto c = make<PathAngleCritic>({}, context(diff, T, 0.1));
  c->set_reference(straight.ref);
  EXPECT_NEAR(c->params().tx, 0.7f, 1e-5);  // pose 3 (the first 0.22 m along) + offset 4
  Batch b(T, 3, 2, 2);
  b.pose(0, 0, 0.f, 0.f, kPi / 2);
  b.pose(1, 0, 0.f, 0.f, kPi / 4);
  b.pose(0, 1, 0.f, 0.f, kPi);  // facing away
  b.pose(1, 1, 0.f, 0.f, kPi);
  auto sum = lane_sums(*c, b);
  EXPECT_NEAR(sum[0], 2.2 * (kPi / 2 + kPi / 4) / 2, 1e-5);
  EXPECT_NEAR(sum[1], 2.2 * kPi, 1e-4);
  // No directional preference: the reverse heading is as good.
  auto n = make<PathAngleCritic>({{"mode", std::int64_t(1)}}, context(diff, T, 0.1));
  n->set_reference(straight.ref);
  sum = lane_sums(*n, b);
  EXPECT_NEAR(sum[1], 0.0, 1e-5);
  EXPECT_NEAR(sum[0], 2.2 * (kPi / 2 + kPi / 4) / 2, 1e-5);
  // Facing the pose ahead (within max_angle_to_furthest): off.
  straight.ref.extension[kVehYaw] = 0.3f;
  c->set_reference(straight.ref);
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
  // The path asks for reverse (its headings point back): mode 2 takes the reversed bearing.
  PathRef back(ground_test::polyline({{0, 0}, {5, 0}}, 0.1), 0.0, 0.0, kPi);
  for (auto& p : back.poses) p = Pose::from_yaw(p.position, kPi);
  auto f = make<PathAngleCritic>({{"mode", std::int64_t(2)}}, context(diff, T, 0.1));
  f->set_reference(back.ref);
  EXPECT_EQ(f->params().active, 0);  // backing towards the pose: heading pi is right
  back.ref.extension[kVehYaw] = kPi / 2;
  f->set_reference(back.ref);
  EXPECT_EQ(f->params().active, 1);
  EXPECT_NEAR(lane_sums(*f, b)[1], 0.0, 1e-5);
}

TEST(GroundCritics, TheProvidersPathIndexIsThePoseAheadBeforeTheNearestOne) {
  PlanarTestModel diff;
  InitContext ctx = context(diff, 5, 0.1);
  ctx.reference_extensions.push_back("path_index");  // index 3
  auto c = make<PathFollowCritic>({}, ctx);
  PathRef l(ground_test::polyline({{0, 0}, {1, 0}, {1, 2}}, 0.1), 0.8, 0.0, 0.0);
  c->set_reference(l.ref);
  EXPECT_EQ(c->params().path_start, 0);  // the provider says pose 0
  l.ref.extension[3] = 5.f;
  c->set_reference(l.ref);
  EXPECT_EQ(c->params().path_start, 5);
  auto nearest = make<PathFollowCritic>({}, context(diff, 5, 0.1));
  nearest->set_reference(l.ref);
  EXPECT_EQ(nearest->params().path_start, 8);  // no path_index: the pose nearest to the vehicle
}

TEST(GroundCritics, PathCriticsAreOffWithoutAPath) {
  PlanarTestModel diff;
  auto c = make<PathFollowCritic>({}, context(diff, 2, 0.1));
  c->set_reference(at(0, 0, 0, 5, 0));
  Batch b(2, 3, 2, 1);
  b.pose(1, 0, 1.f, 1.f, 0.f);
  EXPECT_EQ(lane_sums(*c, b)[0], 0.0);
}

// ---- errors -------------------------------------------------------------------------

TEST(GroundCritics, MissingElementsFailAtInitNamingCriticAndElement) {
  PlanarTestModel no_heading(false, false, false);
  // A model without vx: constraint needs it.
  class Rotator final : public Dynamics {
   public:
    Rotator() {
      s_.elements = {{"x", "", ""}, {"y", "", ""}, {"theta", "", ""}};
      c_.elements = {{"wz", "", ""}};
    }
    const VectorSpec& state_spec() const override { return s_; }
    const VectorSpec& control_spec() const override { return c_; }
    void step(const BatchView<const float>&, const BatchView<const float>&, float,
              const BatchView<float>&) const override {}
    VectorSpec s_, c_;
  } rot;
  std::string e = init_error<PreferForwardCritic>({}, context(rot, 2, 0.1));
  EXPECT_NE(e.find("prefer_forward"), std::string::npos) << e;
  EXPECT_NE(e.find("'vx'"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  e = init_error<GoalAngleCritic>({}, context(no_heading, 2, 0.1));
  EXPECT_NE(e.find("goal_angle"), std::string::npos) << e;
  EXPECT_NE(e.find("heading"), std::string::npos) << e;
  // Without dynamics: an error.
  InitContext none;
  none.horizon = 2;
  e = init_error<TwirlingCritic>({}, none);
  EXPECT_NE(e.find("twirling"), std::string::npos) << e;
}

TEST(GroundCritics, ParameterErrorsAreOneLine) {
  PlanarTestModel diff;
  std::string e = init_error<ConstraintCritic>({{"vx_min", 1.0}, {"vx_max", 0.5}}, context(diff, 2, 0.1));
  EXPECT_NE(e.find("vx_min"), std::string::npos) << e;
  e = init_error<GoalCritic>({{"cost_power", std::int64_t(0)}}, context(diff, 2, 0.1));
  EXPECT_NE(e.find("cost_power"), std::string::npos) << e;
  e = init_error<VelocityDeadbandCritic>({{"deadband_velocities", std::vector<double>{0.1, 0.1}}},
                                         context(diff, 2, 0.1));
  EXPECT_NE(e.find("deadband_velocities"), std::string::npos) << e;
  e = init_error<PathAngleCritic>({{"mode", std::int64_t(3)}}, context(diff, 2, 0.1));
  EXPECT_NE(e.find("mode"), std::string::npos) << e;
  e = init_error<GoalCritic>({{"threshold_to_consider", -1.0}}, context(diff, 2, 0.1));
  EXPECT_NE(e.find("threshold_to_consider"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

}  // namespace
