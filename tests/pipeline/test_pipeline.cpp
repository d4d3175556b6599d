// build_pipeline(): YAML -> registry -> configured, initialised plugins -> optimizer.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "mppi/config.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"
#include "common/registry_options.hpp"

using namespace mppi;

namespace {

const char* kYaml = R"(controller: {rollouts: 128, horizon: 30, dt: 0.05, lambda: 1.0, nu: 1.0, tail_init: zero, seed: 3, threads: 2}
dynamics: {plugin: double_integrator, params: {dims: 2, max_accel: 4.0}}
sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0]}}
smoother: {plugin: savitzky_golay, params: {window: 9, order: 2, mode: history}}
costs:
  - {name: goal, plugin: quadratic_goal, weight: 2.0, params: {q: [4, 4, 0.4, 0.4], reference_dims: 2, terminal_weight: 5}}
)";

using mppi_test::build_tree_only;

std::string build_error(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  Registry reg(build_tree_only());
  std::string err;
  try {
    PipelineConfig cfg = parse_pipeline(yaml, "test.yaml", overrides);
    BuildOptions bo;
    bo.with_transport = false;
    auto p = build_pipeline(cfg, reg, bo, nullptr, &err);
    EXPECT_FALSE(p) << "accepted";
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  return err;
}

}  // namespace

TEST(Pipeline, BuildsFromYamlAndReachesTheGoal) {
  Registry reg(build_tree_only());
  PipelineConfig cfg = parse_pipeline(kYaml, "test.yaml");
  BuildOptions bo;
  bo.with_transport = false;
  std::string err;
  auto p = build_pipeline(cfg, reg, bo, nullptr, &err);
  ASSERT_TRUE(p) << err;
  ASSERT_TRUE(p->optimizer);
  EXPECT_EQ(p->dynamics->nx(), 4);
  EXPECT_EQ(p->smoother->history_length(), 4);
  ASSERT_EQ(p->costs.size(), 1u);
  EXPECT_EQ(p->costs[0].weight, 2.0);
  EXPECT_EQ(p->costs[0].cost->instance_name(), "costs.goal");
  EXPECT_FALSE(p->transport);
  EXPECT_EQ(p->controller_map(), nullptr);
  Reference ref;
  ref.goal.position = {1.0, 0.5, 0.0};
  p->optimizer->set_reference(ref);
  float x[4] = {0, 0, 0, 0};
  for (int i = 0; i < 150; ++i) {
    const float* u = p->optimizer->iterate(x);
    x[0] += x[2] * 0.05f; x[1] += x[3] * 0.05f; x[2] += u[0] * 0.05f; x[3] += u[1] * 0.05f;
    p->optimizer->shift();
  }
  EXPECT_NEAR(x[0], 1.0, 0.1);
  EXPECT_NEAR(x[1], 0.5, 0.1);
}

TEST(Pipeline, SeedOffsetChangesTheNoise) {
  Registry reg(build_tree_only());
  PipelineConfig cfg = parse_pipeline(kYaml, "test.yaml");
  BuildOptions bo;
  bo.with_transport = false;
  std::string err;
  auto a = build_pipeline(cfg, reg, bo, nullptr, &err);
  bo.seed_offset = 1;
  auto b = build_pipeline(cfg, reg, bo, nullptr, &err);
  ASSERT_TRUE(a && b) << err;
  EXPECT_EQ(b->config.controller.seed, 4);
  float x[4] = {0, 0, 0, 0};
  const float ua = a->optimizer->iterate(x)[0];
  const float ub = b->optimizer->iterate(x)[0];
  EXPECT_NE(ua, ub);
}

TEST(Pipeline, ErrorsNameTheInstanceAndTheCause) {
  std::string e = build_error(kYaml, {"smoother.params.window=10"});
  EXPECT_NE(e.find("smoother"), std::string::npos) << e;
  EXPECT_NE(e.find("must be odd"), std::string::npos) << e;
  e = build_error(kYaml, {"smoother.params.window=51"});  // > T = 30, known only at init
  EXPECT_NE(e.find("longer than the horizon T = 30"), std::string::npos) << e;
  e = build_error(kYaml, {"sampler.params.sigma=[1.0, 1.0, 1.0]"});
  EXPECT_NE(e.find("sampler"), std::string::npos) << e;
  EXPECT_NE(e.find("3 controls"), std::string::npos) << e;
  e = build_error(kYaml, {"dynamics.plugin=double_integrater"});
  EXPECT_NE(e.find("test.yaml:2"), std::string::npos) << e;
  e = build_error(kYaml, {"costs.goal.params.q=[1, 1]"});
  EXPECT_NE(e.find("costs.goal"), std::string::npos) << e;
  EXPECT_NE(e.find("4 states"), std::string::npos) << e;
}
