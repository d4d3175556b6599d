// Dynamic parameters: RuntimeParameters validates a change as the YAML loader
// does, takes only parameters declared dynamic, restores the previous value
// when the plugin refuses, and the executive applies a change between two
// control cycles of a running loop.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <variant>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/pipeline.hpp"
#include "common/registry_options.hpp"

namespace fs = std::filesystem;

namespace {

// The quadrotor with its navigation cost (declares dynamic weights), flown in model_sim.
const char* kYaml =
    "controller: {rollouts: 64, horizon: 20, dt: 0.02, rate: 50, lambda: 0.02, threads: 1, seed: 2,\n"
    "             failsafe: hover}\n"
    "dynamics: {plugin: quadrotor}\n"
    "sampler: {plugin: gaussian, params: {sigma: [2.0, 0.02, 0.02, 0.01]}}\n"
    "costs:\n"
    "  - {name: navigation, plugin: quadrotor_navigation}\n"
    "transport: {plugin: model_sim}\n"
    "mission: {start: [0, 0, 1], goals: [[3, 0, 1]], goal_tolerance: 0.2, timeout: 60}\n"
    "run: {duration: 3, plots: false, save_maps: false}\n";

double number(const mppi::ParamValue& v) { return std::get<double>(v); }

std::unique_ptr<mppi::LoadedPipeline> build(const mppi::Registry& reg) {
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(kYaml, "dyn.yaml");
  mppi::BuildOptions bo;
  bo.with_transport = false;
  bo.with_optimizer = false;
  std::string err;
  auto p = mppi::build_pipeline(cfg, reg, bo, nullptr, &err);
  EXPECT_TRUE(p) << err;
  return p;
}

}  // namespace

TEST(RuntimeParameters, ListsEveryPluginParameterByItsKeyPath) {
  mppi::Registry reg(mppi_test::build_tree_only());
  auto p = build(reg);
  ASSERT_TRUE(p);
  const auto* e = p->parameters.find("costs.navigation.w_collision");
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->plugin, "quadrotor_navigation");
  EXPECT_TRUE(e->spec->dynamic);
  EXPECT_EQ(p->parameters.find("costs.navigation.params.w_collision"), e) << "the YAML path names it too";
  EXPECT_NE(p->parameters.find("dynamics.mass"), nullptr);
  EXPECT_NE(p->parameters.find("sampler.sigma"), nullptr);
  EXPECT_EQ(p->parameters.find("costs.navigation.nonsense"), nullptr);
}

TEST(RuntimeParameters, SetValidatesLikeTheLoaderAndChangesNothingOnFailure) {
  mppi::Registry reg(mppi_test::build_tree_only());
  auto p = build(reg);
  ASSERT_TRUE(p);
  auto& rp = p->parameters;
  const auto* w = rp.find("costs.navigation.w_limits");
  ASSERT_NE(w, nullptr);
  const double before = number(w->spec->current);
  std::string why;
  EXPECT_FALSE(rp.set_yaml("costs.navigation.w_limits", "-3", &why));
  EXPECT_NE(why.find("costs.navigation.w_limits"), std::string::npos) << why;
  EXPECT_NE(why.find("out of range"), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos);
  EXPECT_DOUBLE_EQ(number(w->spec->current), before);
  EXPECT_FALSE(rp.set_yaml("costs.navigation.w_limits", "abc", &why));
  EXPECT_NE(why.find("expected double"), std::string::npos) << why;
  EXPECT_FALSE(rp.set_yaml("dynamics.mass", "1.0", &why)) << "mass is not dynamic";
  EXPECT_NE(why.find("read-only while running"), std::string::npos) << why;
  EXPECT_FALSE(rp.set_yaml("costs.navigation.w_limit", "1", &why));
  EXPECT_NE(why.find("did you mean 'costs.navigation.w_limits'"), std::string::npos) << why;
  // q_slow has 12 entries: a list of 3 is refused by its declared size
  EXPECT_FALSE(rp.set_yaml("costs.navigation.q_slow", "[1, 2, 3]", &why));
  EXPECT_DOUBLE_EQ(number(w->spec->current), before);

  ASSERT_TRUE(rp.set_yaml("costs.navigation.w_limits", "2.5e5", &why)) << why;
  EXPECT_DOUBLE_EQ(number(w->spec->current), 2.5e5);
}

TEST(RuntimeParameters, ExecutiveAppliesAChangeBetweenCyclesOfARunningLoop) {
  const fs::path dir = fs::path(testing::TempDir()) / "dynamic_params";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(kYaml, (dir / "dyn.yaml").string());
  mppi::ExecutiveOptions eo;
  eo.output_dir = (dir / "out").string();
  eo.quiet = true;
  eo.handle_signals = false;
  std::string err;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  // before the run: applied at once
  ASSERT_TRUE(exec->set_parameter("costs.navigation.w_collision", "2e8", &err)) << err;
  std::atomic<bool> ok{false}, refused{false};
  std::string refused_why;
  std::thread caller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the loop is running by now
    std::string why;
    ok = exec->set_parameter("costs.navigation.w_limits", "3e5", &why);
    refused = !exec->set_parameter("costs.navigation.w_limits", "-1", &refused_why);
  });
  const mppi::RunResult r = exec->run();
  caller.join();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(ok.load());
  EXPECT_TRUE(refused.load());
  EXPECT_NE(refused_why.find("out of range"), std::string::npos) << refused_why;
  EXPECT_DOUBLE_EQ(number(exec->parameters().find("costs.navigation.w_limits")->spec->current), 3e5);
  EXPECT_DOUBLE_EQ(number(exec->parameters().find("costs.navigation.w_collision")->spec->current), 2e8);
}
