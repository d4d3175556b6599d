// The `simulator` plugin as the pipeline loads it (through the registry),
// flown with the real `quadrotor` dynamics plugin's conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/map_source.hpp"
#include "mppi/mission.hpp"
#include "mppi/registry.hpp"
#include "mppi/transport.hpp"

namespace {

struct Loaded {
  mppi::Registry reg;
  std::shared_ptr<mppi::Dynamics> dyn;
  std::shared_ptr<mppi::Transport> sim;
  mppi::ParameterDeclarer dyn_params, sim_params;
  mppi::MissionSpec mission;
  std::string error;
  bool load() {
    dyn = reg.create_as<mppi::Dynamics>("quadrotor", mppi::PluginKind::kDynamics, &error);
    if (!dyn) return false;
    sim = reg.create_as<mppi::Transport>("simulator", mppi::PluginKind::kTransport, &error);
    if (!sim) return false;
    dyn->declare_parameters(dyn_params);
    sim->declare_parameters(sim_params);
    return true;
  }
  template <class T> void set(const std::string& name, T v) {
    const mppi::ParamSpec* s = sim_params.find(name);
    ASSERT_NE(s, nullptr) << name;
    s->assign(mppi::ParamValue(v));
  }
  bool init(std::uint64_t seed) {
    mppi::InitContext c;
    c.instance = "dynamics";
    if (!dyn->init(c, &error)) return false;
    mppi::InitContext t;
    t.instance = "transport";
    t.dynamics = dyn.get();
    t.mission = &mission;
    t.seed = seed;
    return sim->init(t, &error);
  }
};

TEST(SimulatorPlugin, LoadsAndHoversWithTheQuadrotorModel) {
  Loaded L;
  ASSERT_TRUE(L.load()) << L.error;
  EXPECT_EQ(L.sim->clock_mode(), mppi::ClockMode::kSimulated);
  L.set("wind", false);
  L.set("noise", false);
  L.set("estimator", std::string("truth"));
  L.set("model_error", 0.0);
  L.mission.start_position = {3, 4, 2};
  L.mission.start_yaw = 0.5;
  L.mission.goals = {{10, 4, 2}};
  ASSERT_TRUE(L.init(1)) << L.error;
  const int nx = L.dyn->nx(), nu = L.dyn->nu();
  ASSERT_EQ(nx, 12);
  std::vector<float> u(static_cast<std::size_t>(nu));
  L.dyn->nominal_control(u.data());
  double t = 0;
  for (int i = 0; i < 100; ++i) {
    L.sim->advance_to(t);
    auto s = L.sim->latest_state();
    ASSERT_NE(s.x, nullptr);
    mppi::CommandOut c;
    c.time = s.time;
    c.u = u.data();
    L.sim->send_command(c);
    t += 0.02;
  }
  auto s = L.sim->latest_state();
  ASSERT_TRUE(L.dyn->bind_pose_layout(nullptr));
  const std::array<double, 3> p = L.dyn->pose(s.x).position;
  EXPECT_NEAR(p[0], 3, 1e-3);
  EXPECT_NEAR(p[1], 4, 1e-3);
  EXPECT_NEAR(p[2], 2, 1e-3);
  EXPECT_NEAR(s.x[5], 0.5, 1e-4) << "yaw in the model's layout";
  ASSERT_NE(L.sim->true_state(), nullptr);
  for (int i = 0; i < nx; ++i) EXPECT_FLOAT_EQ(s.x[i], L.sim->true_state()[i]) << "truth estimator, element " << i;
  std::string why;
  EXPECT_FALSE(L.sim->finished(&why)) << why;
  bool has_energy = false;
  for (const auto& m : L.sim->metrics())
    if (m.key == "energy_wh") { has_energy = true; EXPECT_GT(m.value, 0.0); }
  EXPECT_TRUE(has_energy);
  L.sim->stop();
}

TEST(SimulatorPlugin, RejectsAnInvalidConfiguration) {
  Loaded L;
  ASSERT_TRUE(L.load()) << L.error;
  L.set("gust_period", 2.0);
  L.set("gust_duration", 5.0);
  EXPECT_FALSE(L.init(1));
  EXPECT_NE(L.error.find("gust_duration"), std::string::npos) << L.error;
  EXPECT_NE(L.error.find("transport"), std::string::npos) << "names the instance: " << L.error;
}

TEST(SimulatorPlugin, CollidesWithTheForestGeometry) {
  // The paper's 2D forest (poles of r = 0.16 m on a 4 m grid from (2, 2): one at (6, 2)), its
  // exact geometry handed to the simulator as the pipeline does.
  Loaded L;
  ASSERT_TRUE(L.load()) << L.error;
  auto forest = L.reg.create_as<mppi::MapSource>("forest", mppi::PluginKind::kMapSource, &L.error);
  ASSERT_TRUE(forest) << L.error;
  mppi::ParameterDeclarer fp;
  forest->declare_parameters(fp);
  mppi::InitContext fc;
  fc.instance = "world";
  ASSERT_TRUE(forest->init(fc, &L.error)) << L.error;
  mppi::VoxelGrid grid;
  forest->initialize(grid);
  ASSERT_NE(forest->geometry(), nullptr);
  L.set("wind", false);
  L.set("noise", false);
  L.set("estimator", std::string("truth"));
  L.set("model_error", 0.0);
  L.mission.start_position = {6, 2 - 0.16 - 0.27 - 0.05, 1.5};  // 5 cm clear of the pole at (6, 2)
  L.mission.goals = {{6, 30, 1.5}};
  mppi::InitContext c;
  c.instance = "dynamics";
  ASSERT_TRUE(L.dyn->init(c, &L.error)) << L.error;
  mppi::InitContext t;
  t.instance = "transport";
  t.dynamics = L.dyn.get();
  t.mission = &L.mission;
  t.geometry = forest->geometry();
  t.world = &grid;
  t.seed = 2;
  ASSERT_TRUE(L.sim->init(t, &L.error)) << L.error;
  std::vector<float> u(4);
  L.dyn->nominal_control(u.data());
  u[1] = -2e-4f;  // a small roll torque: drift towards +y, into the pole
  std::string why;
  double time = 0;
  for (int i = 0; i < 250 && !L.sim->finished(&why); ++i) {
    L.sim->advance_to(time);
    auto s = L.sim->latest_state();
    mppi::CommandOut cmd;
    cmd.time = s.time;
    cmd.u = u.data();
    L.sim->send_command(cmd);
    time += 0.02;
  }
  EXPECT_EQ(why, "collision");
  const float* x = L.sim->true_state();
  EXPECT_GT(x[1], 2 - 0.16 - 0.27 - 0.01) << "stopped at contact, not before";
  EXPECT_LT(x[1], 2 - 0.16 - 0.27 + 0.01);
  L.sim->stop();
}

}  // namespace
