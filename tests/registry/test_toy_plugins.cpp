// The `empty` map source and the `model_sim` transport, created through the
// registry from the build tree and driven directly.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "mppi/dynamics.hpp"
#include "mppi/map_source.hpp"
#include "mppi/mission.hpp"
#include "mppi/registry.hpp"
#include "mppi/transport.hpp"
#include "common/registry_options.hpp"

namespace {

/// x' = u in three dimensions (position only).
class SingleIntegrator final : public mppi::Dynamics {
 public:
  SingleIntegrator() {
    for (const char* n : {"x", "y", "z"}) xs_.elements.push_back({n, "m", "world ENU"});
    for (const char* n : {"vx", "vy", "vz"}) us_.elements.push_back({n, "m/s", "world ENU"});
  }
  const mppi::VectorSpec& state_spec() const override { return xs_; }
  bool declare_pose_layout(mppi::PoseLayout* l) const override {  // a point: no heading
    *l = {0, 1, 2, -1};
    return true;
  }
  const mppi::VectorSpec& control_spec() const override { return us_; }
  void step(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u, float dt,
            const mppi::BatchView<float>& xn) const override {
    for (int i = 0; i < 3; ++i)
      for (int l = 0; l < x.lanes; ++l) xn(0, i, l) = x(0, i, l) + u(0, i, l) * dt;
  }

 private:
  mppi::VectorSpec xs_, us_;
};

using mppi_test::build_tree_only;

void set(mppi::ParameterDeclarer& d, const std::string& name, const mppi::ParamValue& v) {
  const mppi::ParamSpec* s = d.find(name);
  ASSERT_NE(s, nullptr) << name;
  std::string err;
  ASSERT_TRUE(s->IsValid(v, &err)) << name << ": " << err;
  s->assign(v);
}

struct Sim {
  std::shared_ptr<mppi::Transport> t;
  mppi::ParameterDeclarer params;
};

std::unique_ptr<Sim> make_sim(const mppi::Registry& r) {
  auto s = std::make_unique<Sim>();
  std::string err;
  s->t = r.create_as<mppi::Transport>("model_sim", mppi::PluginKind::kTransport, &err);
  EXPECT_NE(s->t, nullptr) << err;
  if (s->t) s->t->declare_parameters(s->params);
  return s;
}

bool init(mppi::Plugin& p, const mppi::Dynamics* dyn, const mppi::MissionSpec* mission,
          std::string* err) {
  mppi::InitContext ctx;
  ctx.instance = "transport";
  ctx.dt = 0.05;
  ctx.dynamics = dyn;
  ctx.mission = mission;
  return p.init(ctx, err);
}

void command(mppi::Transport& t, double time, double computation, float vx) {
  float u[3] = {vx, 0.f, 0.f};
  mppi::CommandOut c;
  c.time = time;
  c.computation_time = computation;
  c.u = u;
  t.send_command(c);
}

TEST(ModelSim, StartsAtTheGivenStateInSimulatedTime) {
  mppi::Registry r(build_tree_only());
  auto s = make_sim(r);
  ASSERT_TRUE(s->t);
  set(s->params, "initial_state", std::vector<double>{1, 2, 3});
  SingleIntegrator dyn;
  std::string err;
  ASSERT_TRUE(init(*s->t, &dyn, nullptr, &err)) << err;
  s->t->start();
  EXPECT_EQ(s->t->clock_mode(), mppi::ClockMode::kSimulated);
  EXPECT_EQ(s->t->now(), 0.0);
  mppi::StateSample st = s->t->latest_state();
  ASSERT_NE(st.x, nullptr);
  EXPECT_TRUE(st.fresh);
  EXPECT_FLOAT_EQ(st.x[0], 1.f);
  EXPECT_FLOAT_EQ(st.x[2], 3.f);
  EXPECT_FALSE(s->t->latest_state().fresh);  // nothing new until time advances
  s->t->advance_to(0.5);  // no command yet: the nominal (zero) input holds
  st = s->t->latest_state();
  EXPECT_TRUE(st.fresh);
  EXPECT_DOUBLE_EQ(st.time, 0.5);
  EXPECT_FLOAT_EQ(st.x[0], 1.f);
  EXPECT_EQ(s->t->true_state(), st.x);
}

TEST(ModelSim, AppliesEachCommandAfterTheConfiguredDelay) {
  mppi::Registry r(build_tree_only());
  for (double delay : {0.0, 0.25}) {
    auto s = make_sim(r);
    ASSERT_TRUE(s->t);
    set(s->params, "delay", delay);
    SingleIntegrator dyn;
    std::string err;
    ASSERT_TRUE(init(*s->t, &dyn, nullptr, &err)) << err;
    command(*s->t, 0.0, 0.123, 1.f);  // computation time ignored: delay is fixed
    s->t->advance_to(1.0);
    EXPECT_NEAR(s->t->latest_state().x[0], 1.0 - delay, 1e-5) << delay;
    // A second command at t = 1 takes over after the delay as well.
    command(*s->t, 1.0, 0.0, -2.f);
    s->t->advance_to(2.0);
    EXPECT_NEAR(s->t->latest_state().x[0], (1.0 - delay) + delay * 1.0 - 2.0 * (1.0 - delay), 1e-5)
        << delay;
    EXPECT_DOUBLE_EQ(s->t->now(), 2.0);
  }
}

TEST(ModelSim, DefaultDelayIsTheMeasuredComputationTime) {
  mppi::Registry r(build_tree_only());
  auto s = make_sim(r);
  ASSERT_TRUE(s->t);
  SingleIntegrator dyn;
  std::string err;
  ASSERT_TRUE(init(*s->t, &dyn, nullptr, &err)) << err;
  command(*s->t, 0.0, 0.1, 1.f);
  s->t->advance_to(1.0);
  EXPECT_NEAR(s->t->latest_state().x[0], 0.9, 1e-5);
}

TEST(ModelSim, StartsAtTheMissionStartAndFinishesAtTheLastGoal) {
  mppi::Registry r(build_tree_only());
  auto s = make_sim(r);
  ASSERT_TRUE(s->t);
  set(s->params, "delay", 0.0);
  mppi::MissionSpec mission;
  mission.start_position = {-1.0, 0.0, 2.0};
  mission.goals = {{1.0, 0.0, 2.0}, {3.0, 0.0, 2.0}};
  mission.goal_tolerance = 0.2;
  SingleIntegrator dyn;  // no odometry conversion: position goes into the first three elements
  std::string err;
  ASSERT_TRUE(init(*s->t, &dyn, &mission, &err)) << err;
  const float* x = s->t->latest_state().x;
  EXPECT_FLOAT_EQ(x[0], -1.f);
  EXPECT_FLOAT_EQ(x[2], 2.f);
  command(*s->t, 0.0, 0.0, 1.f);
  std::string why;
  double t = 0.0;
  while (!s->t->finished(&why) && t < 10.0) {
    t += 0.05;
    s->t->advance_to(t);
  }
  EXPECT_EQ(why, "model_sim: last goal reached");
  EXPECT_NEAR(t, 3.8, 0.051);  // 4 m minus the tolerance at 1 m/s
  double distance = -1, time = -1;
  for (const auto& m : s->t->metrics()) {
    if (m.key == "distance_m") distance = m.value;
    if (m.key == "time_s") time = m.value;
  }
  EXPECT_NEAR(distance, t, 1e-4);
  EXPECT_NEAR(time, t, 1e-9);
}

TEST(ModelSim, RejectsAnInitialStateOfTheWrongSize) {
  mppi::Registry r(build_tree_only());
  auto s = make_sim(r);
  ASSERT_TRUE(s->t);
  set(s->params, "initial_state", std::vector<double>{1, 2});
  SingleIntegrator dyn;
  std::string err;
  EXPECT_FALSE(init(*s->t, &dyn, nullptr, &err));
  EXPECT_NE(err.find("transport: init failed: initial_state has 2 values but the dynamics' "
                     "state has 3"),
            std::string::npos)
      << err;
  auto s2 = make_sim(r);
  EXPECT_FALSE(init(*s2->t, nullptr, nullptr, &err));
  EXPECT_NE(err.find("needs a dynamics plugin"), std::string::npos) << err;
}

TEST(ModelSim, WritesOneTrajectoryRowPerControlStep) {
  const std::string dir = ::testing::TempDir() + "model_sim_traj_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  mppi::Registry r(build_tree_only());
  auto s = make_sim(r);
  ASSERT_TRUE(s->t);
  set(s->params, "delay", 0.0);
  SingleIntegrator dyn;
  mppi::InitContext ctx;
  ctx.instance = "transport";
  ctx.dt = 0.1;
  ctx.dynamics = &dyn;
  ctx.output_dir = dir;
  std::string err;
  ASSERT_TRUE(s->t->init(ctx, &err)) << err;
  mppi::Reference ref;
  ref.goal_index = 1;
  for (int k = 0; k < 3; ++k) {
    command(*s->t, 0.1 * k, 0.0, 2.f);
    mppi::IterationReport rep;
    rep.iteration_ms = 1.5;
    rep.min_cost = 7.0;
    rep.reference = &ref;
    s->t->report(rep);
    s->t->advance_to(0.1 * (k + 1));
  }
  s->t->stop();
  std::ifstream in(dir + "/trajectory.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header, "t,true_x,true_y,true_z,cmd_vx,cmd_vy,cmd_vz,cost,iteration_ms,goal_index,failsafe");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 3u);
  // Row k: t = 0.1 k, x = 0.2 k (2 m/s since t = 0), the command 2 m/s.
  EXPECT_EQ(rows[0], "0.000000,0,0,0,2,0,0,7,1.500000,1,0");
  EXPECT_EQ(rows[2].rfind("0.200000,0.4", 0), 0u) << rows[2];
  std::filesystem::remove_all(dir);
}

TEST(EmptyMap, FillsTheDeclaredGeometryWithFreeCells) {
  mppi::Registry r(build_tree_only());
  std::string err;
  auto map = r.create_as<mppi::MapSource>("empty", mppi::PluginKind::kMapSource, &err);
  ASSERT_NE(map, nullptr) << err;
  mppi::ParameterDeclarer d;
  map->declare_parameters(d);
  set(d, "size", std::vector<std::int64_t>{4, 5, 6});
  set(d, "resolution", std::vector<double>{0.5, 1.0, 0.25});
  set(d, "origin", std::vector<double>{-1.0, -2.0, 0.5});
  set(d, "outside", std::string("occupied"));
  mppi::InitContext ctx;
  ctx.instance = "map";
  ASSERT_TRUE(map->init(ctx, &err)) << err;
  mppi::VoxelGrid grid;
  map->initialize(grid);
  EXPECT_EQ(grid.nx(), 4);
  EXPECT_EQ(grid.ny(), 5);
  EXPECT_EQ(grid.nz(), 6);
  EXPECT_EQ(grid.geometry().resolution[2], 0.25);
  EXPECT_EQ(grid.geometry().origin[1], -2.0);
  EXPECT_EQ(grid.count(mppi::Cell::kFree), 120u);
  EXPECT_EQ(grid.at_point(-0.9f, -1.9f, 0.6f), mppi::Cell::kFree);
  EXPECT_EQ(grid.at_point(5.f, 0.f, 1.f), mppi::Cell::kOccupied);
  EXPECT_EQ(map->geometry(), nullptr);
}

TEST(EmptyMap, RejectsAnEmptyGeometry) {
  mppi::Registry r(build_tree_only());
  std::string err;
  auto map = r.create_as<mppi::MapSource>("empty", mppi::PluginKind::kMapSource, &err);
  ASSERT_NE(map, nullptr) << err;
  mppi::ParameterDeclarer d;
  map->declare_parameters(d);
  // Out of the declared range: the core's validation refuses it.
  EXPECT_FALSE(d.find("size")->IsValid(std::vector<std::int64_t>{0, 5, 6}, &err));
  EXPECT_FALSE(d.find("size")->IsValid(std::vector<std::int64_t>{5, 6}, &err));
  // A grid too large is caught by the plugin's own cross-parameter check.
  set(d, "size", std::vector<std::int64_t>{100000, 100000, 10});
  mppi::InitContext ctx;
  ctx.instance = "world";
  EXPECT_FALSE(map->init(ctx, &err));
  EXPECT_EQ(err.rfind("world: invalid configuration: ", 0), 0u) << err;
  EXPECT_NE(err.find("100000"), std::string::npos) << err;
}

}  // namespace
