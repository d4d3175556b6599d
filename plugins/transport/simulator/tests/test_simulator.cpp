// The `simulator` transport: collisions, energy, hover, motor lag, wind,
// model error, command delay, estimator, trajectory.csv.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/mission.hpp"
#include "goal_sequence.hpp"
#include "mppi/quadrotor/model.hpp"
#include "mppi/voxel_grid.hpp"
#include "sim_models.hpp"
#include "simulator.hpp"
#include "sim_test_util.hpp"

namespace {

using namespace simtest;

// ---- collisions -------------------------------------------------------------

TEST(SimulatorCollision, SphereAgainstCylinder) {
  Rig g;
  g.quiet();
  g.init();
  const double touch[3] = {5 + 0.16 + 0.26, 0, 2};
  const double clear[3] = {5 + 0.16 + 0.28, 0, 2};
  EXPECT_TRUE(g.sim.contact(touch, 0, false));
  EXPECT_FALSE(g.sim.contact(clear, 0, false));
  const double diag[3] = {5 + 0.3, 0.3, 4};  // 0.424 - 0.16 = 0.264 < 0.27
  EXPECT_TRUE(g.sim.contact(diag, 0, false));
}

TEST(SimulatorCollision, GroundAndLanding) {
  Rig g;
  g.quiet();
  g.init();
  const double low[3] = {0, 0, 0.2};
  EXPECT_TRUE(g.sim.contact(low, 0, false)) << "flying below the sphere radius touches the ground";
  EXPECT_FALSE(g.sim.contact(low, -0.3, true)) << "descending on the landing leg is not a collision";
  const double rest[3] = {0, 0, 0.05};
  EXPECT_FALSE(g.sim.contact(rest, -0.4, true)) << "a gentle touchdown is a landing";
  EXPECT_TRUE(g.sim.contact(rest, -2.5, true)) << "a crash on the landing leg is a collision";
  // near the ground next to the pole: the pole still counts while landing
  const double by_pole[3] = {5.3, 0, 0.1};
  EXPECT_TRUE(g.sim.contact(by_pole, 0, true));
  const double away[3] = {6.0, 0, 0.1};
  EXPECT_FALSE(g.sim.contact(away, 0, true));
}

TEST(SimulatorCollision, ContactsWithinMergeTimeCountOnce) {
  Rig g;
  g.quiet();
  g.init();
  g.sim.register_contact(1.00);
  g.sim.register_contact(1.05);
  g.sim.register_contact(1.12);  // 0.07 s after the last contact: same event
  EXPECT_EQ(g.sim.collisions(), 1);
  g.sim.register_contact(1.30);
  EXPECT_EQ(g.sim.collisions(), 2);
}

TEST(SimulatorCollision, FlyingIntoThePoleEndsTheTrial) {
  Rig g;
  g.quiet();
  g.init();
  double* x = g.sim.mutable_plant().mutable_x();
  x[quad::kX] = 4.5;
  x[quad::kVx] = 1.0;  // towards the pole at 1 m/s: contact after ~0.07 s
  float u[4];
  g.dyn.nominal_control(u);
  std::string why;
  double t = 0;
  for (int i = 0; i < 50 && !g.sim.finished(&why); ++i) g.cycle(t += 0.02, u);
  ASSERT_TRUE(g.sim.finished(&why));
  EXPECT_EQ(why, "collision");
  EXPECT_EQ(g.sim.collisions(), 1);
}

TEST(SimulatorConfig, RefusesADynamicsWithoutRotorSpeeds) {
  struct NoRotors : TestQuad {
    bool command_to_actuators(const float*, mppi::ActuatorsData*, std::string* err) const override {
      *err = "no rotors here";
      return false;
    }
  } dyn;
  mppi::sim::Simulator sim;
  mppi::ParameterDeclarer decl;
  sim.declare_parameters(decl);
  mppi::MissionSpec mission;
  mppi::InitContext ctx;
  ctx.instance = "transport";
  ctx.dynamics = &dyn;
  ctx.mission = &mission;
  std::string err;
  EXPECT_FALSE(sim.init(ctx, &err));
  EXPECT_NE(err.find("transport"), std::string::npos) << err;
  EXPECT_NE(err.find("no rotors here"), std::string::npos) << err;
  EXPECT_NE(err.find("model_sim"), std::string::npos) << "suggests the fix: " << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << "one line";
}

// ---- energy, hover, lag -------------------------------------------------------

TEST(SimulatorEnergy, HoverPowerAbout194W) {
  Params<double> P;
  const double w = P.hover_rotor_speed();
  const double ws[4] = {w, w, w, w};
  EXPECT_NEAR(quad::total_power(ws), 194.0, 2.0);

  Rig g;
  g.quiet();
  g.init();
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  for (int i = 0; i < 500; ++i) g.cycle(t += 0.02, u);  // 10 s
  EXPECT_NEAR(g.sim.energy_wh(), quad::total_power(ws) * 10.0 / 3600.0, 1e-3);
}

TEST(SimulatorPlant, HoverHoldsWithNominalCommandAndNoWind) {
  Rig g;
  g.quiet();
  g.init();
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  for (int i = 0; i < 250; ++i) g.cycle(t += 0.02, u);  // 5 s
  const double* x = g.sim.plant().x();
  EXPECT_NEAR(x[quad::kX], 0.0, 1e-3);
  EXPECT_NEAR(x[quad::kY], 0.0, 1e-3);
  EXPECT_NEAR(x[quad::kZ], 1.5, 1e-3);
  EXPECT_NEAR(x[quad::kVz], 0.0, 1e-3);
  EXPECT_LT(g.sim.distance_m(), 1e-2);
  std::string why;
  EXPECT_FALSE(g.sim.finished(&why)) << why;
}

TEST(SimulatorPlant, HeavierPlantSinksUnderNominalCommand) {
  Rig g;
  g.quiet();
  g.set("mass_factor", 1.1);
  g.init();
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  for (int i = 0; i < 25; ++i) g.cycle(t += 0.02, u);  // 0.5 s
  // a = -g * 0.1/1.1 ~ -0.89 m/s^2 -> vz ~ -0.45 m/s after 0.5 s
  EXPECT_NEAR(g.sim.plant().x()[quad::kVz], -9.81 * 0.1 / 1.1 * 0.5, 0.05);
}

TEST(SimulatorPlant, MotorLagAsymmetricTimeConstants) {
  mppi::sim::Plant plant;
  mppi::sim::PlantParams pp;
  plant.configure(pp);
  const double e1 = 1.0 - std::exp(-1.0);
  // speeding up: 63 % of the step after tau_up = 12.5 ms
  EXPECT_NEAR(plant.lag(400, 800, 0.0125), 400 + 400 * e1, 1e-9);
  // slowing down: 63 % after tau_down = 25 ms, only 39 % after 12.5 ms
  EXPECT_NEAR(plant.lag(800, 400, 0.025), 800 - 400 * e1, 1e-9);
  EXPECT_NEAR(plant.lag(800, 400, 0.0125), 800 - 400 * (1 - std::exp(-0.5)), 1e-9);
  // many small steps give the same as one (exact discretisation)
  double w = 400;
  for (int i = 0; i < 25; ++i) w = plant.lag(w, 800, 0.0005);
  EXPECT_NEAR(w, 400 + 400 * e1, 1e-9);
  // the command is clamped to the rotor limits
  EXPECT_LE(plant.lag(800, 5000, 1.0), 838.0);
  EXPECT_GE(plant.lag(100, -50, 1.0), 0.0);
}

// ---- wind ---------------------------------------------------------------------

TEST(SimulatorWind, MeanVarianceAndGustWindow) {
  mppi::sim::Wind wind;
  mppi::sim::WindParams wp;
  wind.configure(wp, 123);
  EXPECT_FALSE(wind.gust_active(0.0));
  EXPECT_FALSE(wind.gust_active(14.99));
  EXPECT_TRUE(wind.gust_active(15.0));
  EXPECT_TRUE(wind.gust_active(19.99));
  EXPECT_FALSE(wind.gust_active(20.01));
  EXPECT_TRUE(wind.gust_active(36.0));
  const int n = 200000;
  double sx = 0, sxx = 0, sy = 0, gy = 0, gyy = 0;
  for (int i = 0; i < n; ++i) {
    double f[3];
    wind.sample(5.0, f);  // no gust
    sx += f[0]; sxx += f[0] * f[0]; sy += f[1];
    EXPECT_EQ(f[2], 0.0);
    wind.sample(17.0, f);  // gust
    gy += f[1]; gyy += f[1] * f[1];
  }
  const double mx = sx / n, vx = sxx / n - mx * mx, mg = gy / n, vg = gyy / n - mg * mg;
  EXPECT_NEAR(mx, 1.0, 0.01);
  EXPECT_NEAR(vx, 0.5, 0.01);
  EXPECT_NEAR(sy / n, 0.0, 1e-12);
  EXPECT_NEAR(mg, 1.0, 0.01);
  EXPECT_NEAR(vg, 0.5, 0.01);
}

TEST(SimulatorWind, SimulatedWindStatistics) {
  Rig g;
  g.set("noise", false);
  g.set("estimator", std::string("truth"));
  g.set("end_on_collision", false);
  g.init();
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  for (int i = 0; i < 1000; ++i) g.cycle(t += 0.02, u);  // 20 s: 5 s of gust
  double m[3], s[3];
  g.sim.wind_stats(m, s);
  EXPECT_NEAR(m[0], 1.0, 0.02);
  EXPECT_NEAR(m[1], 0.25, 0.02);  // 1 N during a quarter of the time
  // pushed downwind along +x
  EXPECT_GT(g.sim.plant().x()[quad::kX], 1.0);
}

// ---- model error ----------------------------------------------------------------

TEST(SimulatorModelError, DrawWithinBoundsAndReproducible) {
  std::vector<double> first;
  double lo = 2, hi = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    Rig a, b;
    a.init(seed);
    b.init(seed);
    EXPECT_DOUBLE_EQ(a.sim.mass_factor(), b.sim.mass_factor());
    EXPECT_DOUBLE_EQ(a.sim.inertia_factor(), b.sim.inertia_factor());
    for (double f : {a.sim.mass_factor(), a.sim.inertia_factor()}) {
      EXPECT_GE(f, 0.9);
      EXPECT_LE(f, 1.1);
      lo = std::min(lo, f);
      hi = std::max(hi, f);
    }
    EXPECT_NEAR(a.sim.plant().params().body.mass, 0.716 * a.sim.mass_factor(), 1e-12);
    EXPECT_NEAR(a.sim.plant().params().body.Jzz, 0.012 * a.sim.inertia_factor(), 1e-12);
  }
  EXPECT_LT(lo, 0.95);
  EXPECT_GT(hi, 1.05);
}

// ---- command delay ------------------------------------------------------------

TEST(SimulatorDelay, CommandLandsAfterTheDelay) {
  for (const char* mode : {"fixed", "measured"}) {
    Rig g;
    g.quiet();
    g.set("delay_mode", std::string(mode));
    g.set("delay", 0.05);
    g.init();
    const double hover = g.sim.applied_rotor_command()[0];
    g.sim.advance_to(0.0);
    auto s = g.sim.latest_state();
    const float zero[4] = {0, 0, 0, 0};
    mppi::CommandOut c;
    c.time = s.time;
    c.computation_time = 0.05;  // measured mode uses this
    c.u = zero;
    g.sim.send_command(c);
    g.sim.advance_to(0.046);
    EXPECT_DOUBLE_EQ(g.sim.applied_rotor_command()[0], hover) << mode;
    g.sim.advance_to(0.056);
    EXPECT_DOUBLE_EQ(g.sim.applied_rotor_command()[0], 0.0) << mode;
  }
}

TEST(SimulatorDelay, NanCommandIsRejected) {
  Rig g;
  g.quiet();
  g.init();
  const double hover = g.sim.applied_rotor_command()[0];
  const float bad[4] = {NAN, 0, 0, 0};
  g.cycle(0.02, bad);
  g.sim.advance_to(0.1);
  EXPECT_DOUBLE_EQ(g.sim.applied_rotor_command()[0], hover);
  bool found = false;
  for (const auto& m : g.sim.metrics())
    if (m.key == "rejected_commands") { EXPECT_EQ(m.value, 1.0); found = true; }
  EXPECT_TRUE(found);
}

// ---- estimator --------------------------------------------------------------------

TEST(SimulatorEstimator, NoisyEstimateTracksTheTruth) {
  Rig g;
  g.set("wind", false);
  g.set("mass_factor", 1.0);
  g.init(3);
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  double max_err = 0, max_yaw = 0;
  for (int i = 0; i < 500; ++i) {
    g.cycle(t += 0.02, u);
    const auto& e = g.sim.estimator().estimate();
    const double* x = g.sim.plant().x();
    max_err = std::max(max_err, std::hypot(e.position[0] - x[0], e.position[1] - x[1], e.position[2] - x[2]));
    double phi, th, psi;
    quad::euler_zxy_from_rotation(e.R.data(), &phi, &th, &psi);
    max_yaw = std::max(max_yaw, std::fabs(quad::wrap_angle(psi - x[quad::kPsi])));
  }
  EXPECT_LT(max_err, 0.15);
  EXPECT_LT(max_yaw, 0.05);
  // The estimate is not the truth (noise is on).
  auto s = g.sim.latest_state();
  const float* xt = g.sim.true_state();
  double d = 0;
  for (int i = 0; i < 12; ++i) d += std::fabs(s.x[i] - xt[i]);
  EXPECT_GT(d, 0.0);
}

TEST(SimulatorEstimator, SameSeedSameRun) {
  auto run = [](std::uint64_t seed) {
    Rig g;
    g.init(seed);
    float u[4];
    g.dyn.nominal_control(u);
    double t = 0;
    for (int i = 0; i < 100; ++i) g.cycle(t += 0.02, u);
    auto s = g.sim.latest_state();
    return std::vector<float>(s.x, s.x + 12);
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

// ---- outputs ------------------------------------------------------------------------

TEST(SimulatorOutput, TrajectoryCompleteAfterStop) {
  const std::string dir = std::string(MPPI_TEST_BINARY_DIR) + "/tests/sim_traj_out";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    Rig g;
    g.quiet();
    g.out_dir = dir;
    g.set("flush_rows", 7);
    g.init();
    float u[4];
    g.dyn.nominal_control(u);
    double t = 0;
    for (int i = 0; i < 53; ++i) g.cycle(t += 0.02, u);
    // a cycle cut short (no report): its row is still written by stop()
    g.sim.advance_to(t += 0.02);
    g.sim.latest_state();
    g.sim.stop();
    g.sim.stop();  // idempotent
  }
  std::ifstream in(dir + "/trajectory.csv");
  ASSERT_TRUE(in.good());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("t,true_x,true_y,true_z", 0), 0u) << line;
  std::size_t ncols = std::count(line.begin(), line.end(), ',') + 1;
  EXPECT_EQ(ncols, 1u + 24 + 4 + 4 + 3 + 4);
  int rows = 0;
  double last_t = -1;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), ncols) << "row " << rows;
    EXPECT_GT(v[0], last_t);
    last_t = v[0];
    if (rows <= 53) {
      EXPECT_DOUBLE_EQ(v[ncols - 4], 42.0);  // cost
      EXPECT_DOUBLE_EQ(v[ncols - 3], 1.5);   // iteration_ms
      EXPECT_NEAR(v[3], 1.5, 1e-3);          // true z
    }
  }
  EXPECT_EQ(rows, 54);
}

TEST(SimulatorOutput, TimeoutFinishesWithMetrics) {
  Rig g;
  g.quiet();
  g.mission.timeout = 1.0;
  g.init();
  float u[4];
  g.dyn.nominal_control(u);
  double t = 0;
  std::string why;
  for (int i = 0; i < 100 && !g.sim.finished(&why); ++i) g.cycle(t += 0.02, u);
  EXPECT_EQ(why, "mission timeout");
  double time = -1, compl_ = -1;
  for (const auto& m : g.sim.metrics()) {
    if (m.key == "time_s") time = m.value;
    if (m.key == "completion_percent") compl_ = m.value;
  }
  EXPECT_NEAR(time, 1.0, 0.003);
  EXPECT_NEAR(compl_, 0.0, 1e-6);
}

// ---- closed loop ----------------------------------------------------------------

/// A geometric (Lee-style) position controller on the ESTIMATED state: enough
/// to show the simulated vehicle, its sensors and its estimator fly together.
struct PointController {
  Params<double> P;  // nominal model
  double kp = 3.0, kd = 3.0, ki = 0.5, kR = 120.0, kw = 18.0, vmax = 1.5;
  double integ[3] = {0, 0, 0};
  void command(const float* x, const double* goal, double yaw, double dt, float* u) {
    double a[3], vd[3];
    for (int i = 0; i < 3; ++i) vd[i] = kp / kd * (goal[i] - x[i]);
    const double vn = std::sqrt(vd[0] * vd[0] + vd[1] * vd[1] + vd[2] * vd[2]);
    for (double& v : vd) if (vn > vmax) v *= vmax / vn;
    for (int i = 0; i < 3; ++i) {
      integ[i] += (goal[i] - x[i]) * dt;
      integ[i] = std::max(-2.0, std::min(2.0, integ[i]));
      a[i] = kd * (vd[i] - x[6 + i]) + ki * integ[i];
    }
    a[2] += P.gravity;
    double R[9];
    quad::rotation_zxy<double>(x[3], x[4], x[5], R);
    const double an = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const double b3[3] = {a[0] / an, a[1] / an, a[2] / an};
    const double b1c[3] = {std::cos(yaw), std::sin(yaw), 0};
    double b2[3] = {b3[1] * b1c[2] - b3[2] * b1c[1], b3[2] * b1c[0] - b3[0] * b1c[2], b3[0] * b1c[1] - b3[1] * b1c[0]};
    const double n2 = std::sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2]);
    for (double& v : b2) v /= n2;
    const double b1[3] = {b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2], b2[0] * b3[1] - b2[1] * b3[0]};
    const double Rd[9] = {b1[0], b2[0], b3[0], b1[1], b2[1], b3[1], b1[2], b2[2], b3[2]};
    double E[9];  // Rd^T R - R^T Rd
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        double m1 = 0, m2 = 0;
        for (int k = 0; k < 3; ++k) { m1 += Rd[3 * k + r] * R[3 * k + c]; m2 += R[3 * k + r] * Rd[3 * k + c]; }
        E[3 * r + c] = m1 - m2;
      }
    const double eR[3] = {0.5 * E[7], 0.5 * E[2], 0.5 * E[3]};
    u[0] = static_cast<float>(P.mass * (a[0] * R[2] + a[1] * R[5] + a[2] * R[8]));
    u[1] = static_cast<float>(P.Jxx * (-kR * eR[0] - kw * x[9]));
    u[2] = static_cast<float>(P.Jyy * (-kR * eR[1] - kw * x[10]));
    u[3] = static_cast<float>(P.Jzz * (-kR * eR[2] - kw * x[11]));
  }
};

TEST(SimulatorClosedLoop, FliesToAPointWithWindNoiseAndModelError) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Rig g;
    g.pole.cx = 100;  // out of the way
    g.mission.goals = {{10, 5, 3}};
    g.land = false;
    g.init(seed);
    PointController pc;
    const double goal[3] = {10, 5, 3};
    float u[4];
    double t = 0;
    for (int i = 0; i < 700; ++i) {  // 14 s at 50 Hz (before the first gust), command delayed by 10 ms
      g.sim.advance_to(t);
      auto s = g.sim.latest_state();
      ASSERT_NE(s.x, nullptr);
      pc.command(s.x, goal, 0.3, 0.02, u);
      mppi::CommandOut c;
      c.time = s.time;
      c.computation_time = 0.01;
      c.u = u;
      g.sim.send_command(c);
      t += 0.02;
    }
    const double* x = g.sim.plant().x();
    EXPECT_NEAR(x[0], 10, 0.5) << "seed " << seed;
    EXPECT_NEAR(x[1], 5, 0.5) << "seed " << seed;
    EXPECT_NEAR(x[2], 3, 0.5) << "seed " << seed;
    const auto& e = g.sim.estimator().estimate();
    const double est_err = std::hypot(e.position[0] - x[0], e.position[1] - x[1], e.position[2] - x[2]);
    const double vel_err = std::hypot(e.velocity[0] - x[6], e.velocity[1] - x[7], e.velocity[2] - x[8]);
    EXPECT_LT(est_err, 0.12) << "seed " << seed;
    EXPECT_LT(vel_err, 0.12) << "seed " << seed;
    std::printf("seed %llu: estimate error %.3f m, %.3f m/s\n", static_cast<unsigned long long>(seed), est_err, vel_err);
    EXPECT_NEAR(x[quad::kPsi], 0.3, 0.05) << "seed " << seed;
    EXPECT_EQ(g.sim.collisions(), 0);
    std::string why;
    EXPECT_TRUE(g.sim.finished(&why)) << "reaching the only goal without landing completes the mission";
    EXPECT_EQ(why, "mission complete");
    double rmse = -1, compl_ = -1;
    for (const auto& m : g.sim.metrics()) {
      if (m.key == "estimator_position_rmse_m") rmse = m.value;
      if (m.key == "completion_percent") compl_ = m.value;
    }
    EXPECT_GT(rmse, 0.0);
    EXPECT_LT(rmse, 0.1) << "seed " << seed;
    EXPECT_DOUBLE_EQ(compl_, 100.0);
    std::printf("seed %llu: final error (%.3f %.3f %.3f) m, estimator rmse %.4f m, energy %.3f Wh\n",
                static_cast<unsigned long long>(seed), x[0] - 10, x[1] - 5, x[2] - 3, rmse,
                g.sim.energy_wh());
  }
}

TEST(SimulatorClosedLoop, GentleLandingIsNotACollisionACrashIs) {
  Rig g;
  g.pole.cx = 100;
  g.mission.goals = {{2, 0, 1.5}};
  g.land = true;
  g.init(4);
  mppi::plugins::GoalSequenceOptions gso;
  gso.land = g.land;
  mppi::plugins::GoalSequence tracker(g.mission, gso);
  PointController pc;
  pc.vmax = 0.8;
  float u[4];
  double t = 0;
  std::string why;
  bool saw_landing = false;
  for (int i = 0; i < 1500 && !g.sim.finished(&why); ++i) {
    g.sim.advance_to(t);
    auto s = g.sim.latest_state();
    const auto& ref = tracker.update(mppi::Pose::from_yaw({s.x[0], s.x[1], s.x[2]}, 0.0));
    saw_landing = saw_landing || ref.extension[0] != 0.f;
    pc.command(s.x, ref.goal.position.data(), ref.goal.yaw(), 0.02, u);
    mppi::CommandOut c;
    c.time = s.time;
    c.computation_time = 0.01;
    c.u = u;
    g.sim.send_command(c);
    mppi::IterationReport r;
    r.reference = &ref;
    g.sim.report(r);
    t += 0.02;
  }
  EXPECT_TRUE(saw_landing);
  EXPECT_EQ(why, "mission complete");
  EXPECT_EQ(g.sim.collisions(), 0);
  EXPECT_LT(g.sim.plant().x()[quad::kZ], 0.2);
  EXPECT_GT(t, 2.0) << "1 m across and 1.5 m down at <= 0.8 m/s take a while";

  // The same descent dropped at 3 m/s onto the ground is a crash.
  Rig h;
  h.quiet();
  h.pole.cx = 100;
  h.mission.goals = {{0, 0, 1.5}};  // reached at the start: the landing leg
  h.land = true;
  h.init();
  h.sim.mutable_plant().mutable_x()[quad::kVz] = -3.0;
  const float off[4] = {0, 0, 0, 0};
  t = 0;
  why.clear();
  for (int i = 0; i < 100 && !h.sim.finished(&why); ++i) h.cycle(t += 0.02, off);
  EXPECT_EQ(why, "collision");
  EXPECT_EQ(h.sim.collisions(), 1);
}

// ---- a complete run folder for scripts/plot_run.py -------------------------------

/// Three poles and a horizontal bar above the ground z = 0.
class SmallForest : public mppi::WorldGeometry {
 public:
  struct Cyl { double a[3], b[3], r; int axis; };
  std::vector<Cyl> c = {{{3, -1, 0}, {3, -1, 8}, 0.16, 2},
                        {{8, -1, 0}, {8, -1, 8}, 0.16, 2},
                        {{11, 5, 0}, {11, 5, 8}, 0.16, 2},
                        {{0, -3, 3}, {16, -3, 3}, 0.16, 0}};
  static double cyl_dist(const Cyl& k, const double* p) {
    const int u = (k.axis + 1) % 3, v = (k.axis + 2) % 3;
    const double dr = std::hypot(p[u] - k.a[u], p[v] - k.a[v]) - k.r;
    const double da = std::max(k.a[k.axis] - p[k.axis], p[k.axis] - k.b[k.axis]);
    if (dr > 0 && da > 0) return std::hypot(dr, da);
    return std::max(dr, da);
  }
  double distance(const double* p) const override {
    double d = p[2];
    for (const auto& k : c) d = std::min(d, cyl_dist(k, p));
    return d;
  }
  std::array<double, 6> bounds() const override { return {-2, -6, 0, 18, 8, 6}; }
  std::vector<std::string> primitives() const override {
    std::vector<std::string> out;
    char buf[160];
    for (const auto& k : c) {
      std::snprintf(buf, sizeof buf, "cylinder %g %g %g %g %g %g %g", k.a[0], k.a[1], k.a[2], k.b[0], k.b[1],
                    k.b[2], k.r);
      out.push_back(buf);
    }
    out.push_back("ground 0");
    return out;
  }
};

TEST(SimulatorOutput, WritesPlotFixture) {
  const std::string dir = std::string(MPPI_TEST_BINARY_DIR) + "/tests/plot_fixture";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/maps");
  SmallForest forest;
  mppi::GridGeometry gg;
  gg.size = {20, 14, 12};
  gg.resolution = {1.0, 1.0, 0.5};
  gg.origin = {-2, -6, 0};
  mppi::VoxelGrid world(gg, mppi::Cell::kFree), seen(gg, mppi::Cell::kUnknown);
  for (int iz = 0; iz < 12; ++iz)
    for (int iy = 0; iy < 14; ++iy)
      for (int ix = 0; ix < 20; ++ix) {
        const auto ctr = world.center(ix, iy, iz);
        if (forest.distance(ctr.data()) < 0.75 && ctr[2] > 0.5) world.set(ix, iy, iz, mppi::Cell::kOccupied);
      }
  std::string err;
  ASSERT_TRUE(world.save(dir + "/maps/world.grid", &err)) << err;
  {
    std::ofstream f(dir + "/world_primitives.txt");
    for (const auto& l : forest.primitives()) f << l << "\n";
  }
  Rig g;
  g.mission.goals = {{6, 4, 1.5}, {14, 2, 2.5}};
  g.land = false;
  g.out_dir = dir;
  mppi::InitContext ctx;
  ctx.instance = "transport";
  ctx.dynamics = &g.dyn;
  ctx.geometry = &forest;
  ctx.mission = &g.mission;
  g.reference_context(&ctx);
  ctx.seed = 5;
  ctx.output_dir = dir;
  ASSERT_TRUE(g.sim.init(ctx, &err)) << err;
  mppi::plugins::GoalSequenceOptions gso;
  gso.land = g.land;
  mppi::plugins::GoalSequence tracker(g.mission, gso);
  PointController pc;
  float u[4];
  double t = 0;
  int snap = 0;
  std::string why;
  for (int i = 0; i < 2500 && !g.sim.finished(&why); ++i) {
    g.sim.advance_to(t);
    auto s = g.sim.latest_state();
    const auto& ref = tracker.update(mppi::Pose::from_yaw({s.x[0], s.x[1], s.x[2]}, 0.0));
    pc.command(s.x, ref.goal.position.data(), ref.goal.yaw(), 0.02, u);
    mppi::CommandOut c;
    c.time = s.time;
    c.computation_time = 0.005;
    c.u = u;
    g.sim.send_command(c);
    // the "discovered" map: cells within 3 m of the vehicle
    for (int iz = 0; iz < 12; ++iz)
      for (int iy = 0; iy < 14; ++iy)
        for (int ix = 0; ix < 20; ++ix) {
          const auto ctr = seen.center(ix, iy, iz);
          if (std::hypot(ctr[0] - s.x[0], ctr[1] - s.x[1], ctr[2] - s.x[2]) < 3.0)
            seen.set(ix, iy, iz, world.at(ix, iy, iz));
        }
    mppi::IterationReport r;
    r.min_cost = 100.0 / (1.0 + t);
    r.iteration_ms = 2.0;
    r.reference = &ref;
    g.sim.report(r);
    if (i % 250 == 0) {
      char name[64];
      std::snprintf(name, sizeof name, "/maps/map_%04d.grid", snap++);
      ASSERT_TRUE(seen.save(dir + name, &err)) << err;
    }
    t += 0.02;
  }
  g.sim.stop();
  ASSERT_TRUE(seen.save(dir + "/maps/map_final.grid", &err)) << err;
  EXPECT_EQ(why, "mission complete");
  std::ofstream js(dir + "/summary.json");
  js << "{\n  \"metrics\": {";
  bool first = true;
  for (const auto& m : g.sim.metrics()) {
    js << (first ? "" : ",") << "\n    \"" << m.key << "\": " << m.value;
    first = false;
  }
  js << "\n  },\n  \"config\": {\"mission\": {\"start_position\": [0, 0, 1.5], \"goals\": [[6, 4, 1.5], "
        "[14, 2, 2.5]], \"max_speed\": 1.5}, \"run\": {\"map_snapshot_period\": 5.0}}\n}\n";
}

}  // namespace
