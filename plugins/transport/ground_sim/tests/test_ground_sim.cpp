// The `ground_sim` transport: the plant against the model, delay and lag,
// footprint collisions against a box, goals with a heading, the timeout,
// metrics of a scripted run, determinism, bad parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "ground_sim_test_util.hpp"
#include "plant.hpp"

using mppi::gsim::Plant;
using namespace gsim_test;
namespace ground = mppi::ground;

TEST(GroundSimPlant, MatchesTheModelWithoutNoise) {
  ground::ModelParams P;
  P.model = ground::kDiffDrive;
  P.channels = 2;
  P.velocity_states = 1;
  P.lo[0] = -1.f; P.hi[0] = 1.f; P.lo[1] = -2.f; P.hi[1] = 2.f;
  for (int j = 0; j < 2; ++j) { P.acc_up[j] = 2.f; P.acc_down[j] = 3.f; }
  Plant plant;
  plant.configure(P, 0.1, {}, 7);
  plant.reset(0.0, 0.0, 0.0);
  const float dt = 0.01f;
  const ground::StepConstants C = ground::make_step_constants(P, dt, 0.1);
  float s[5] = {0, 0, 0, 0, 0};
  for (int k = 0; k < 300; ++k) {
    const float u[2] = {k < 150 ? 0.8f : -0.3f, k < 100 ? 1.0f : -0.5f};
    plant.step(dt, u);
    float uu[2] = {u[0], u[1]};
    ground::project(P, uu);
    ground::step_lane(P, C, s, uu);
  }
  const auto& st = plant.state();
  EXPECT_NEAR(st.x, s[0], 1e-5);
  EXPECT_NEAR(st.y, s[1], 1e-5);
  EXPECT_NEAR(st.theta, std::remainder(static_cast<double>(s[2]), 2 * M_PI), 1e-5);
  EXPECT_FLOAT_EQ(st.v[0], s[3]);
  EXPECT_FLOAT_EQ(st.v[1], s[4]);
  EXPECT_NEAR(st.vx, s[3], 1e-6);  // no slip: the body speed is the wheels'
}

TEST(GroundSimPlant, SlipSlowsAndSkids) {
  ground::ModelParams P;
  P.channels = 2;
  P.lo[0] = -1.f; P.hi[0] = 1.f; P.lo[1] = -2.f; P.hi[1] = 2.f;
  for (int j = 0; j < 2; ++j) P.acc_up[j] = P.acc_down[j] = INFINITY;
  mppi::gsim::SlipParams slip;
  slip.longitudinal = 0.2;
  slip.lateral = 0.1;
  Plant plant;
  plant.configure(P, 0.0, slip, 1);
  plant.reset(0.0, 0.0, 0.0);
  const float u[2] = {1.0f, 0.5f};
  plant.step(0.01, u);
  EXPECT_NEAR(plant.state().vx, 0.8, 1e-6);
  EXPECT_NEAR(plant.state().wz, 0.4, 1e-6);
  EXPECT_NEAR(plant.state().vy, 0.1 * 0.8 * 0.4, 1e-6);
}

TEST(GroundSim, DelayAndLagAreVisible) {
  Rig r;
  r.with_world = false;
  std::string err;
  ASSERT_TRUE(r.init({{"delay_mode", S("fixed")}, {"delay", 0.1}, {"actuator_time_constant", 0.2},
                      {"acceleration_limits", false}},
                     &err))
      << err;
  r.command(0.5, 0.0, 0.0);
  r.sim.advance_to(0.05);
  EXPECT_EQ(r.sim.applied_command()[0], 0.f);  // still in flight
  EXPECT_EQ(r.sim.plant().state().x, 0.0);
  r.sim.advance_to(0.1);
  EXPECT_EQ(r.sim.applied_command()[0], 0.5f);
  r.sim.advance_to(0.3);
  // First-order lag from the moment it acts: v(0.2 s) = 0.5 (1 - e^-1).
  EXPECT_NEAR(r.sim.plant().state().v[0], 0.5 * (1.0 - std::exp(-1.0)), 1e-4);
  // A measured computation time delays it the same way.
  Rig m;
  m.with_world = false;
  ASSERT_TRUE(m.init({{"acceleration_limits", false}}, &err)) << err;
  m.command(0.5, 0.0, 0.0, 0.04);
  m.sim.advance_to(0.035);
  EXPECT_EQ(m.sim.applied_command()[0], 0.f);
  m.sim.advance_to(0.05);
  EXPECT_EQ(m.sim.applied_command()[0], 0.5f);
}

TEST(GroundSim, CircleFootprintCollidesWithTheBox) {
  Rig r;
  std::string err;
  ASSERT_TRUE(r.init({{"radius", 0.3}, {"acceleration_limits", false}}, &err)) << err;
  EXPECT_NEAR(r.sim.clearance(3.0, 0.0, 0.0), 0.2, 1e-12);
  EXPECT_NEAR(r.sim.clearance(3.3, 1.2, 0.0), std::hypot(0.2, 0.2) - 0.3, 1e-12);
  r.drive(0.5, 0.0, 20.0);
  ASSERT_TRUE(r.sim.finished(nullptr));
  std::string why;
  r.sim.finished(&why);
  EXPECT_NE(why.find("collision"), std::string::npos) << why;
  EXPECT_EQ(r.sim.collisions(), 1);
  EXPECT_NEAR(r.sim.plant().state().x, 3.2, 0.01);  // stopped where the disc touched the face
  EXPECT_LE(r.sim.min_clearance(), 0.0);
  EXPECT_EQ(r.metric("success"), 0.0);
}

TEST(GroundSim, PolygonFootprintCollidesWhereTheDiscWouldNot) {
  Rig r;
  std::string err;
  // 1.2 m long, 0.4 m wide, its front 0.9 m ahead of the origin.
  ASSERT_TRUE(r.init({{"footprint", V{0.9, -0.2, 0.9, 0.2, -0.3, 0.2, -0.3, -0.2}}, {"acceleration_limits", false}},
                     &err))
      << err;
  EXPECT_NEAR(r.sim.clearance(2.5, 0.0, 0.0), 0.1, 1e-12);
  EXPECT_LE(r.sim.clearance(2.7, 0.0, 0.0), 0.0);
  EXPECT_NEAR(r.sim.clearance(2.7, 0.0, M_PI / 2), 3.5 - 2.9, 1e-12);  // turned: its side faces the box
  r.drive(0.5, 0.0, 20.0);
  EXPECT_EQ(r.sim.collisions(), 1);
  EXPECT_NEAR(r.sim.plant().state().x, 2.6, 0.01);
}

TEST(GroundSim, GoalWithHeadingNeedsTheYaw) {
  std::string err;
  {
    Rig r;
    r.with_world = false;
    r.m = mission(1.0, 0.0);
    r.m.goals[0].has_yaw = true;
    r.m.goals[0].yaw = 0.0;
    ASSERT_TRUE(r.init({{"acceleration_limits", false}}, &err)) << err;
    r.drive(0.5, 0.0, 10.0);
    EXPECT_TRUE(r.sim.success());
    EXPECT_NEAR(r.sim.now(), 1.6, 0.06);  // 0.8 m at 0.5 m/s: within 0.2 m of the goal
  }
  {
    Rig r;
    r.with_world = false;
    r.m = mission(1.0, 0.0);
    r.m.goals[0].has_yaw = true;
    r.m.goals[0].yaw = M_PI / 2;
    r.m.yaw_tolerance = 0.1;
    ASSERT_TRUE(r.init({{"acceleration_limits", false}}, &err)) << err;
    r.drive(0.5, 0.0, 2.2);
    EXPECT_FALSE(r.sim.finished(nullptr));  // on the goal, the heading wrong
    r.drive(0.0, 1.0, 4.0);                 // turn on the spot
    EXPECT_TRUE(r.sim.success());
    EXPECT_NEAR(r.sim.plant().state().theta, M_PI / 2, 0.1 + 0.05);
  }
}

TEST(GroundSim, TimeoutEndsTheRun) {
  Rig r;
  r.with_world = false;
  r.m = mission(10.0, 0.0, 1.5);
  std::string err;
  ASSERT_TRUE(r.init({}, &err)) << err;
  r.drive(0.0, 0.0, 5.0);
  std::string why;
  ASSERT_TRUE(r.sim.finished(&why));
  EXPECT_NE(why.find("timeout"), std::string::npos) << why;
  EXPECT_NEAR(r.metric("time_s"), 1.5, 1e-9);
  EXPECT_EQ(r.metric("success"), 0.0);
}

TEST(GroundSim, MetricsOfAScriptedRun) {
  Rig r;
  r.with_world = false;
  r.m = mission(100.0, 0.0, 2.0);
  std::string err;
  ASSERT_TRUE(r.init({{"acceleration_limits", true}, {"ax_max", 1.0}, {"ax_min", -1.0}}, &err)) << err;
  r.drive(0.5, 0.0, 3.0);
  // 0.5 s ramp at 1 m/s^2 then 1.5 s at 0.5 m/s: 0.125 + 0.75 m.
  EXPECT_NEAR(r.metric("path_length_m"), 0.875, 0.005);
  EXPECT_NEAR(r.metric("max_speed_mps"), 0.5, 1e-6);
  EXPECT_NEAR(r.metric("mean_speed_mps"), 0.875 / 2.0, 0.005);
  EXPECT_NEAR(r.metric("time_s"), 2.0, 1e-9);
  EXPECT_EQ(r.metric("n_collisions"), 0.0);
  EXPECT_TRUE(std::isinf(r.metric("min_clearance_m")));  // an empty world
  // The acceleration steps from 1 to 0 m/s^2 once (at 0.5 s, a control step):
  // a jerk of 1 / 0.05 s during one step; the RMS is over the 1.9 s after the
  // first two control steps (which start the differences): sqrt(20^2 0.05 / 1.9).
  EXPECT_NEAR(r.metric("jerk_rms_mps3"), std::sqrt(20.0 * 20.0 * 0.05 / 1.9), 1e-4);
  // A constant speed has no jerk.
  Rig c;
  c.with_world = false;
  c.m = mission(100.0, 0.0, 2.0);
  ASSERT_TRUE(c.init({{"acceleration_limits", false}}, &err)) << err;
  c.drive(0.5, 0.0, 3.0);
  EXPECT_LT(c.metric("jerk_rms_mps3"), 1e-6);
}

TEST(GroundSim, DeterministicPerSeed) {
  const Params p{{"slip_longitudinal", 0.05}, {"slip_noise", 0.05}, {"slip_lateral_noise", 0.02},
                 {"estimator", S("odometry")}, {"odometry_noise", V{0.05, 0.05}},
                 {"localization_noise", V{0.05, 0.02}}};
  std::string err;
  Rig a, b, c;
  c.seed = 2;
  for (Rig* r : {&a, &b, &c}) {
    r->with_world = false;
    r->m = mission(100.0, 0.0);
    ASSERT_TRUE(r->init(p, &err)) << err;
    r->drive(0.5, 0.3, 3.0);
  }
  EXPECT_EQ(a.sim.plant().state().x, b.sim.plant().state().x);
  EXPECT_EQ(a.sim.plant().state().y, b.sim.plant().state().y);
  EXPECT_EQ(a.sim.estimate().x, b.sim.estimate().x);
  EXPECT_NE(a.sim.plant().state().x, c.sim.plant().state().x);
  // The odometry estimate is off the truth, but not far (the fixes correct it).
  const double e = std::hypot(a.sim.estimate().x - a.sim.plant().state().x,
                              a.sim.estimate().y - a.sim.plant().state().y);
  EXPECT_GT(e, 0.0);
  EXPECT_LT(e, 0.2);
  EXPECT_GT(a.metric("estimate_error_rms_m"), 0.0);
}

TEST(GroundSim, BadParametersAreOneLine) {
  std::string err;
  {
    Rig r;
    EXPECT_FALSE(r.init({{"footprint", V{0, 0, 1, 0, 1}}}, &err));
    EXPECT_NE(err.find("footprint"), std::string::npos) << err;
  }
  {
    Rig r;
    EXPECT_FALSE(r.init({{"footprint", V{0, 0, 1, 1, 1, 0, 0, 1}}}, &err));  // edges cross
    EXPECT_NE(err.find("footprint"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  }
  {
    Rig r;
    EXPECT_FALSE(r.init({{"vx_min", 1.0}, {"vx_max", 0.5}}, &err));
    EXPECT_NE(err.find("vx_min"), std::string::npos) << err;
  }
  {
    Rig r;
    EXPECT_FALSE(r.init({{"model", S("ackermann")}}, &err));  // the controller's wz is no Ackermann command
    EXPECT_NE(err.find("'wz'"), std::string::npos) << err;
  }
  {
    Rig r;  // an omni plant takes a diff_drive controller's commands (vy = 0)
    EXPECT_TRUE(r.init({{"model", S("omni")}}, &err)) << err;
  }
}

// ---- a complete run folder for scripts/plot_run.py ----------------------------

TEST(GroundSimOutput, WritesPlotFixture) {
  const std::string dir = std::string(MPPI_TEST_BINARY_DIR) + "/tests/ground_plot_fixture";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/maps");
  Rig r;
  r.out_dir = dir;
  r.m = mission(6.0, 3.0);
  r.m.goal_tolerance = 0.3;
  std::string err;
  ASSERT_TRUE(r.init({{"footprint", V{0.4, -0.25, 0.4, 0.25, -0.3, 0.25, -0.3, -0.25}}}, &err)) << err;
  ASSERT_TRUE(r.grid.save(dir + "/maps/world.grid", &err)) << err;
  // Lock-step with a scripted controller that steers around the box; a fake
  // report carries three straight "rollouts" from the current pose.
  std::vector<float> rollouts(3 * 11 * 3);
  int rows = 0;
  for (double t = 0.0; t < 30.0 && !r.sim.finished(nullptr); t += 0.05) {
    const auto& s = r.sim.plant().state();
    const double bearing = std::atan2(3.0 - s.y, 6.0 - s.x);
    const double wz = std::clamp(2.0 * std::remainder(bearing - s.theta, 2 * M_PI), -1.5, 1.5);
    r.command(0.5, wz, r.sim.now());
    r.sim.advance_to(r.sim.now() + 0.05);
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i <= 10; ++i) {
        const double a = s.theta + 0.3 * (k - 1);
        float* x = rollouts.data() + (k * 11 + i) * 3;
        x[0] = static_cast<float>(s.x + 0.1 * i * std::cos(a));
        x[1] = static_cast<float>(s.y + 0.1 * i * std::sin(a));
        x[2] = static_cast<float>(a);
      }
    mppi::IterationReport rep;
    rep.rollout_states = rollouts.data();
    rep.rollout_count = 3;
    rep.horizon = 10;
    rep.nx = 3;
    r.sim.report(rep);
    ++rows;
  }
  ASSERT_TRUE(r.sim.success());
  r.sim.stop();
  {
    std::ofstream f(dir + "/summary.json");
    f << "{\"success\": 1, \"n_collisions\": 0, \"min_clearance_m\": " << r.metric("min_clearance_m")
      << ", \"jerk_rms_mps3\": " << r.metric("jerk_rms_mps3") << ", \"config\": {\"mission\": {\"start\": [0, 0, 0], "
      << "\"goals\": [[6, 3]]}, \"transport\": {\"plugin\": \"ground_sim\", \"params\": {\"footprint\": "
      << "[0.4, -0.25, 0.4, 0.25, -0.3, 0.25, -0.3, -0.25]}}}}\n";
  }
  std::ifstream traj(dir + "/trajectory.csv");
  std::string header, line;
  std::getline(traj, header);
  EXPECT_EQ(header,
            "t,true_x,true_y,true_theta,est_x,est_y,est_theta,cmd_vx,cmd_wz,x,y,theta,vx,vy,wz,speed,clearance,cost,"
            "iteration_ms,goal_index,failsafe");
  int n = 0;
  while (std::getline(traj, line)) ++n;
  EXPECT_EQ(n, rows);
  std::ifstream prim(dir + "/world_primitives.txt");
  std::getline(prim, line);
  EXPECT_EQ(line.rfind("box 4 0 1 2", 0), 0u) << line;
  std::ifstream ro(dir + "/rollouts.csv");
  std::getline(ro, line);
  EXPECT_EQ(line, "t,rollout,step,x,y");
  EXPECT_GE(r.metric("rollout_snapshots"), 5.0);  // one per rollout_period (1 s)
}

TEST(GroundSim, AckermannPlantWithItsOwnWheelbase) {
  std::string err;
  mppi::plugins::AckermannDynamics dyn;
  ASSERT_TRUE(configure(&dyn, {}, &err)) << err;  // wheelbase 0.5, steering angle
  InitContext dctx;
  dctx.instance = "dynamics";
  dctx.dt = 0.05;
  ASSERT_TRUE(dyn.init(dctx, &err)) << err;
  MissionSpec m = mission(100.0, 0.0);
  for (double wheelbase : {0.5, 1.0}) {
    GroundSim sim;
    ASSERT_TRUE(configure(&sim, {{"acceleration_limits", false}, {"wheelbase", wheelbase}}, &err)) << err;
    InitContext ctx;
    ctx.instance = "transport";
    ctx.dynamics = &dyn;
    ctx.mission = &m;
    ASSERT_TRUE(sim.init(ctx, &err)) << err;
    const float u[2] = {0.5f, 0.2f};  // vx, steer
    for (int k = 0; k < 20; ++k) {
      CommandOut c;
      c.time = sim.now();
      c.u = u;
      sim.send_command(c);
      sim.advance_to(sim.now() + 0.05);
    }
    // theta' = vx tan(steer) / wheelbase of the plant, not of the controller's model.
    EXPECT_NEAR(sim.plant().state().theta, 0.5 * std::tan(0.2) / wheelbase * 1.0, 2e-3) << wheelbase;
  }
}

namespace {
/// A world with distance() only (no planar queries): a disc of 0.5 m at (3, 0).
class DiscOnly final : public mppi::WorldGeometry {
 public:
  double distance(const double* p) const override { return std::hypot(p[0] - 3.0, p[1]) - 0.5; }
  std::array<double, 6> bounds() const override { return {2.5, -0.5, 0, 3.5, 0.5, 0}; }
};
}  // namespace

TEST(GroundSim, WorldWithoutPlanarQueriesChecksADisc) {
  Rig r;
  r.with_world = false;
  r.m = mission(8.0, 3.0);
  std::string err;
  ASSERT_TRUE(configure(&r.dyn, {}, &err)) << err;
  InitContext dctx;
  dctx.dt = 0.05;
  ASSERT_TRUE(r.dyn.init(dctx, &err)) << err;
  DiscOnly disc;
  ASSERT_TRUE(configure(&r.sim, {{"radius", 0.3}, {"acceleration_limits", false}}, &err)) << err;
  InitContext ctx;
  ctx.instance = "transport";
  ctx.dynamics = &r.dyn;
  ctx.mission = &r.m;
  ctx.geometry = &disc;
  ASSERT_TRUE(r.sim.init(ctx, &err)) << err;
  EXPECT_NEAR(r.sim.clearance(1.0, 0.0, 0.0), 1.2, 1e-12);
  r.drive(0.5, 0.0, 20.0);
  EXPECT_EQ(r.sim.collisions(), 1);
  EXPECT_NEAR(r.sim.plant().state().x, 2.2, 0.01);
}
