// Every sampler as one line of a pipeline YAML: the double integrator reaches
// its goal with each on the CPU optimizer; bad values and misspelt names are
// one-line errors at their YAML position; with CUDA, the GPU optimizer's first
// update matches the CPU's with each sampler (skipped visibly without a device).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/registry_options.hpp"
#include "mppi/config.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"

#ifdef MPPI_TEST_WITH_CUDA
#include "common/cuda_device.hpp"
#endif

using namespace mppi;

namespace {

std::string yaml(const std::string& sampler, const std::string& backend = "cpu") {
  return "controller: {backend: " + backend +
         ", rollouts: 256, horizon: 30, dt: 0.05, lambda: 1.0, nu: 1.0, tail_init: zero, seed: 3, threads: 2}\n"
         "dynamics: {plugin: double_integrator, params: {dims: 2, max_accel: 4.0}}\n"
         "sampler: " + sampler + "\n"
         "smoother: {plugin: savitzky_golay, params: {window: 9, order: 2, mode: history}}\n"
         "costs:\n"
         "  - {name: goal, plugin: quadratic_goal, weight: 2.0, params: {q: [4, 4, 0.4, 0.4], reference_dims: 2, "
         "terminal_weight: 5}}\n";
}

const std::vector<std::string> kSamplers = {
    "{plugin: gaussian, params: {sigma: [1.0, 1.0]}}",
    "{plugin: colored, params: {sigma: [1.0, 1.0], exponents: [1.0, 2.0]}}",
    "{plugin: nln, params: {sigma: [0.3, 0.3]}}",
    "{plugin: mixture, params: {sigma: [1.0, 1.0], shares: [0.1, 0.05], modes: [nominal, absolute], "
    "means: [[0.5, 0.5], [0, 0]], sigma_scales: [0.5, 0.2]}}",
};

std::unique_ptr<LoadedPipeline> build(const std::string& text, std::string* err) {
  static Registry reg(mppi_test::build_tree_only());
  PipelineConfig cfg = parse_pipeline(text, "test.yaml");
  BuildOptions bo;
  bo.with_transport = false;
  return build_pipeline(cfg, reg, bo, nullptr, err);
}

std::string build_error(const std::string& text) {
  std::string err;
  try {
    auto p = build(text, &err);
    EXPECT_FALSE(p) << "accepted";
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  return err;
}

}  // namespace

TEST(SamplerPipelines, EverySamplerReachesTheGoal) {
  for (const auto& s : kSamplers) {
    std::string err;
    auto p = build(yaml(s), &err);
    ASSERT_TRUE(p) << s << ": " << err;
    Reference ref;
    ref.goal.position = {1.0, 0.5, 0.0};
    p->optimizer->set_reference(ref);
    // From rest 1.1 m away: reaches the goal, then stays near it (the heavier
    // tails of nln and the low frequencies of colored noise make the hold
    // less tight than with white noise).
    float x[4] = {0, 0, 0, 0};
    double closest = 1e9, mean_late = 0;
    const int n = 200, late = 100;
    for (int i = 0; i < n; ++i) {
      const float* u = p->optimizer->iterate(x);
      x[0] += x[2] * 0.05f; x[1] += x[3] * 0.05f; x[2] += u[0] * 0.05f; x[3] += u[1] * 0.05f;
      p->optimizer->shift();
      const double d = std::hypot(x[0] - 1.0, x[1] - 0.5);
      closest = std::min(closest, d);
      if (i >= n - late) mean_late += d / late;
    }
    std::printf("[ pipeline ] %s: closest %.3f m, mean distance over the last %d steps %.3f m\n", s.c_str(), closest,
                late, mean_late);
    EXPECT_LT(closest, 0.05) << s;
    EXPECT_LT(mean_late, 0.2) << s;
  }
}

TEST(SamplerPipelines, BadSamplerInputIsAOneLineErrorAtItsPosition) {
  std::string e = build_error(yaml("{plugin: colord, params: {sigma: [1.0, 1.0], exponents: [1, 1]}}"));
  EXPECT_NE(e.find("test.yaml:3"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'colored'"), std::string::npos) << e;
  e = build_error(yaml("{plugin: colored, params: {sigma: [1.0, 1.0], exponents: [1, 4]}}"));
  EXPECT_NE(e.find("test.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("exponents"), std::string::npos) << e;
  e = build_error(yaml("{plugin: colored, params: {sigma: [1.0, 1.0, 1.0], exponents: [1, 1, 1]}}"));
  EXPECT_NE(e.find("3 controls"), std::string::npos) << e;
  e = build_error(yaml("{plugin: nln, params: {sigma: [1.0, 1.0], log_variance: 9}}"));
  EXPECT_NE(e.find("test.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("log_variance"), std::string::npos) << e;
  e = build_error(yaml("{plugin: mixture, params: {sigma: [1.0, 1.0], shares: [0.7, 0.4]}}"));
  EXPECT_NE(e.find("sampler"), std::string::npos) << e;
  EXPECT_NE(e.find("add up to 1.1"), std::string::npos) << e;
  e = build_error(yaml("{plugin: mixture, params: {sigma: [1.0, 1.0], shares: [0.1], modes: [brake]}}"));
  EXPECT_NE(e.find("test.yaml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("absolute"), std::string::npos) << e;
}

TEST(SamplerPipelines, CudaFirstUpdateMatchesTheCpu) {
#ifndef MPPI_TEST_WITH_CUDA
  GTEST_SKIP() << "no CUDA device: this build has no CUDA backend";
#else
  REQUIRE_DEVICE();
  for (const auto& s : kSamplers) {
    std::string err;
    auto c = build(yaml(s, "cpu"), &err);
    ASSERT_TRUE(c) << err;
    auto g = build(yaml(s, "cuda"), &err);
    ASSERT_TRUE(g) << s << ": " << err;
    Reference ref;
    ref.goal.position = {1.0, 0.5, 0.0};
    c->optimizer->set_reference(ref);
    g->optimizer->set_reference(ref);
    const float x[4] = {0.1f, -0.2f, 0.3f, 0.0f};
    const float* uc = c->optimizer->iterate(x);
    const float uc0 = uc[0], uc1 = uc[1];
    const float* ug = g->optimizer->iterate(x);
    EXPECT_NEAR(ug[0], uc0, 1e-3 * (1 + std::abs(uc0))) << s;
    EXPECT_NEAR(ug[1], uc1, 1e-3 * (1 + std::abs(uc1))) << s;
  }
#endif
}
