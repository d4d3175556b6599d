// The parameterization: section through the loader and the registry: the
// plugins load and fly, and their bad input is one line at its YAML position.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "common/registry_options.hpp"
#include "mppi/config.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"

using namespace mppi;

namespace {

const char* kYaml = R"(controller: {rollouts: 128, horizon: 30, dt: 0.05, lambda: 1.0, nu: 1.0, tail_init: zero, seed: 3, threads: 2}
dynamics: {plugin: double_integrator, params: {dims: 2, max_accel: 4.0}}
sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0]}}
parameterization:
  plugin: spline
  params: {knots: 6, interpolation: cubic}
costs:
  - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 0.4, 0.4], reference_dims: 2, terminal_weight: 5}}
)";

// kYaml with its parameterization params line replaced by `params` (empty: as it is).
std::string yaml_with(const std::string& params) {
  std::string y = kYaml;
  if (params.empty()) return y;
  const std::string line = "  params: {knots: 6, interpolation: cubic}";
  return y.replace(y.find(line), line.size(), params);
}

std::string build_error(const std::vector<std::string>& overrides, const std::string& params = "") {
  Registry reg(mppi_test::build_tree_only());
  std::string err;
  try {
    PipelineConfig cfg = parse_pipeline(yaml_with(params), "test.yaml", overrides);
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

TEST(PipelineParameterization, SplineFromYamlReachesTheGoal) {
  Registry reg(mppi_test::build_tree_only());
  PipelineConfig cfg = parse_pipeline(kYaml, "test.yaml", {});
  EXPECT_EQ(cfg.parameterization.plugin, "spline");
  BuildOptions bo;
  bo.with_transport = false;
  std::string err;
  auto p = build_pipeline(cfg, reg, bo, nullptr, &err);
  ASSERT_TRUE(p) << err;
  ASSERT_TRUE(p->parameterization);
  EXPECT_EQ(p->parameterization->steps(), 6);
  Reference ref;
  ref.goal.position = {1.5, -1.0, 0.0};
  p->optimizer->set_reference(ref);
  float x[4] = {0, 0, 0, 0};
  for (int c = 0; c < 80; ++c) {
    const float* u = p->optimizer->iterate(x);
    for (int i = 0; i < 2; ++i) {  // the model itself, explicit Euler
      x[i] += x[2 + i] * 0.05f;
      x[2 + i] += u[i] * 0.05f;
    }
    p->optimizer->shift();
  }
  EXPECT_LT(std::hypot(x[0] - 1.5, x[1] + 1.0), 0.3) << x[0] << " " << x[1];
}

TEST(PipelineParameterization, BadInputIsOneLineAtItsPosition) {
  std::string e = build_error({"parameterization.params.knots=1"});
  EXPECT_NE(e.find("parameterization.params.knots"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range [2, 100000]"), std::string::npos) << e;
  e = build_error({"parameterization.params.knots=31"});  // > T = 30, known only when bound
  EXPECT_EQ(e, "test.yaml:4:1: parameterization: knots 31 is outside 2..horizon (30 steps); use at most one knot "
               "per step") << e;
  e = build_error({}, "  params: {knots: 6, interpolation: quadratic}");
  EXPECT_EQ(e, "test.yaml:6:37: parameterization.params.interpolation: 'quadratic' is not one of {linear, cubic}");
  e = build_error({}, "  params: {knots: 0}");
  EXPECT_EQ(e, "test.yaml:6:19: parameterization.params.knots: value 0 is out of range [2, 100000]");
  e = build_error({"parameterization.plugin=smooth"}, "  params: {smoothness: [1, 2, 3]}");
  EXPECT_EQ(e, "test.yaml:4:1: parameterization: smoothness has 3 values but the dynamics has 2 controls; give 1 "
               "value (every channel) or 2");
  e = build_error({"parameterization.plugin=splin"});
  EXPECT_NE(e.find("splin"), std::string::npos) << e;
  EXPECT_NE(e.find("spline"), std::string::npos) << e;  // the nearest name
}

// backend: cuda with each parameterisation: built where there is a device,
// else one line saying why (never for want of the parameterisation's device half).
TEST(PipelineParameterization, CudaBackendServesEveryParameterization) {
  for (const char* plugin : {"direct", "smooth", "spline"}) {
    Registry reg(mppi_test::build_tree_only());
    const std::string params = std::string(plugin) == "smooth" ? "  params: {smoothness: [1]}"
                               : std::string(plugin) == "spline" ? "" : "  params: {}";
    PipelineConfig cfg = parse_pipeline(yaml_with(params), "test.yaml",
                                        {std::string("parameterization.plugin=") + plugin, "controller.backend=cuda"});
    BuildOptions bo;
    bo.with_transport = false;
    std::string err;
    auto p = build_pipeline(cfg, reg, bo, nullptr, &err);
    if (p) {
      EXPECT_EQ(p->optimizer->backend(), Backend::kCuda) << plugin;
      continue;
    }
    EXPECT_TRUE(err.find("no CUDA device") != std::string::npos ||
                err.find("this build has no CUDA support") != std::string::npos)
        << plugin << ": " << err;
    EXPECT_EQ(err.find("no CUDA implementation"), std::string::npos) << plugin << ": " << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  }
}

}  // namespace
