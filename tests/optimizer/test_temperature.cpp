// The adaptive temperature (controller.temperature: adaptive): the bisection
// on log lambda, the optimizer's chosen lambda and ESS, determinism, and the
// bad-input errors (C++ API and YAML position).
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gaussian_sampler.hpp"
#include "mppi/config.hpp"
#include "mppi/optimizer.hpp"
#include "optimizer_internal.hpp"
#include "quadratic_goal.hpp"
#include "toy_dynamics.hpp"

using namespace mppi;
using namespace mppi::plugins;

namespace {

// ESS of the normalised weights exp(-(S_k - S_min)/lambda), computed directly.
double ess_at(const std::vector<double>& S, double lambda) {
  std::vector<double> w(S.size());
  double s_min = 0, mean = 0, ess = 0;
  compute_weights(S.data(), static_cast<int>(S.size()), lambda, w.data(), &s_min, &mean, &ess);
  return ess;
}

std::vector<double> spread_costs(int n) {
  std::vector<double> S(n);
  for (int k = 0; k < n; ++k) S[k] = 1000.0 + 37.0 * ((k * 7919) % n);  // a permutation of 1000 + 37 i
  return S;
}

constexpr int kSteps = ControllerSettings::kTemperatureSteps;

double* scratch(int n) {
  static std::vector<double> buf;
  buf.assign(static_cast<std::size_t>(n), 0.0);
  return buf.data();
}

TEST(AdaptiveTemperature, ChoosesTheSmallestLambdaThatMeetsTheGoal) {
  const std::vector<double> S = spread_costs(500);
  const double goal = 50.0, lo = std::log(1e-6), hi = std::log(1e9);
  const double lambda = adaptive_temperature(S.data(), 500, goal, lo, hi, kSteps, scratch(500));
  ASSERT_GT(lambda, 1e-6);
  ASSERT_LT(lambda, 1e9);
  EXPECT_GE(ess_at(S, lambda), goal * (1 - 1e-9));
  // One grid step below misses the goal: the interval has width (hi - lo) / 2^steps in log lambda.
  const double step = (hi - lo) / std::ldexp(1.0, kSteps);
  EXPECT_LT(ess_at(S, lambda * std::exp(-2 * step)), goal);
  // Spacing 37 and ESS 10 % of 500: lambda of the order of the cost spread.
  EXPECT_GT(lambda, 37.0);
  EXPECT_LT(lambda, 37.0 * 500);
}

TEST(AdaptiveTemperature, BoundsAndRejectedRollouts) {
  // Equal costs: every lambda gives ESS = n, so the bisection ends at lambda_min.
  std::vector<double> flat(64, 5.0);
  const double lo = std::log(1e-3), hi = std::log(1e3);
  const double at_min = adaptive_temperature(flat.data(), 64, 64.0, lo, hi, kSteps, scratch(64));
  EXPECT_NEAR(std::log(at_min), lo, 1e-5);
  // A goal above the number of finite costs cannot be met: lambda_max exactly.
  std::vector<double> S = spread_costs(64);
  for (int k = 0; k < 64; k += 2) S[k] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(adaptive_temperature(S.data(), 64, 33.0, lo, hi, kSteps, scratch(64)), std::exp(hi));
  // The non-finite costs are ignored: the same lambda as for the finite ones alone.
  std::vector<double> finite;
  for (int k = 1; k < 64; k += 2) finite.push_back(S[k]);
  EXPECT_EQ(adaptive_temperature(S.data(), 64, 8.0, lo, hi, kSteps, scratch(64)),
            adaptive_temperature(finite.data(), 32, 8.0, lo, hi, kSteps, scratch(32)));
  // None finite: lambda_max, and no NaN.
  std::vector<double> none(8, std::numeric_limits<double>::infinity());
  EXPECT_EQ(adaptive_temperature(none.data(), 8, 1.0, lo, hi, kSteps, scratch(8)), std::exp(hi));
}

// ---- the optimizer ------------------------------------------------------------------------

PipelinePlugins di_pipeline() {
  PipelinePlugins p;
  auto d = std::make_shared<DoubleIntegrator>();
  d->configure(2, 5.0);
  p.dynamics = d;
  auto s = std::make_shared<GaussianSampler>();
  s->configure_diagonal({1.0, 1.0});
  p.sampler = s;
  auto c = std::make_shared<QuadraticGoalCost>();
  c->configure({1, 1, 0.1, 0.1}, {1, 2, 0, 0}, 10.0, 0);
  p.costs.push_back({c, 1.0});
  return p;
}

ControllerSettings settings(int K, double lambda) {
  ControllerSettings s;
  s.rollouts = K;
  s.horizon = 20;
  s.dt = 0.05;
  s.lambda = lambda;
  s.nu = 10.0;
  s.threads = 1;
  s.seed = 7;
  s.tail_init = TailInit::kZero;
  return s;
}

TEST(AdaptiveTemperature, OptimizerMeetsTheTargetWhereTheFixedLambdaCollapses) {
  const int K = 256;
  const float x0[4] = {0, 0, 0, 0};
  // A tiny fixed temperature: all the weight on one rollout.
  ControllerSettings s = settings(K, 1e-4);
  std::string err;
  auto fixed = Optimizer::create(s, di_pipeline(), &err);
  ASSERT_TRUE(fixed) << err;
  fixed->iterate(x0);
  EXPECT_LT(fixed->diagnostics().effective_sample_size, 1.01);
  EXPECT_EQ(fixed->diagnostics().lambda, 1e-4);

  s.temperature = Temperature::kAdaptive;
  s.ess_target = 0.1;
  auto adaptive = Optimizer::create(s, di_pipeline(), &err);
  ASSERT_TRUE(adaptive) << err;
  for (int cycle = 0; cycle < 5; ++cycle) {
    adaptive->iterate(x0);
    const OptimizerDiagnostics& d = adaptive->diagnostics();
    EXPECT_GE(d.effective_sample_size, 0.1 * K * (1 - 1e-9)) << cycle;
    EXPECT_LT(d.effective_sample_size, 0.1 * K * 1.01) << cycle;  // the smallest such lambda
    EXPECT_GT(d.lambda, s.lambda_min);
    EXPECT_LT(d.lambda, s.lambda_max);
    // The weights reported are those of the chosen lambda.
    const std::vector<double> S = adaptive->costs();
    EXPECT_DOUBLE_EQ(ess_at(S, d.lambda), d.effective_sample_size);
    adaptive->shift();
  }
  // Some rollouts share the weight: the sequence moves less abruptly than the best sample's.
  const std::vector<double>& w = adaptive->weights();
  int significant = 0;
  for (double v : w) significant += v > 1e-3;
  EXPECT_GT(significant, 10);
}

TEST(AdaptiveTemperature, SameResultForAnyThreadCount) {
  const float x0[4] = {0.3f, -0.2f, 0, 0};
  std::vector<std::vector<float>> seqs;
  std::vector<double> lambdas;
  for (int threads : {1, 3}) {
    ControllerSettings s = settings(200, 1.0);
    s.threads = threads;
    s.temperature = Temperature::kAdaptive;
    s.ess_target = 0.05;
    s.iterations = 2;
    std::string err;
    auto opt = Optimizer::create(s, di_pipeline(), &err);
    ASSERT_TRUE(opt) << err;
    for (int c = 0; c < 3; ++c) {
      opt->iterate(x0);
      opt->shift();
    }
    seqs.emplace_back(opt->nominal_controls(), opt->nominal_controls() + 20 * 2);
    lambdas.push_back(opt->diagnostics().lambda);
  }
  EXPECT_EQ(seqs[0], seqs[1]);
  EXPECT_EQ(lambdas[0], lambdas[1]);
}

TEST(AdaptiveTemperature, CostToGoWeightingUsesTheChosenLambda) {
  ControllerSettings s = settings(128, 1e-4);
  s.temperature = Temperature::kAdaptive;
  s.ess_target = 0.2;
  s.weighting = Weighting::kCostToGo;
  std::string err;
  auto opt = Optimizer::create(s, di_pipeline(), &err);
  ASSERT_TRUE(opt) << err;
  const float x0[4] = {0, 0, 0, 0};
  opt->iterate(x0);
  EXPECT_GE(opt->diagnostics().effective_sample_size, 0.2 * 128 * (1 - 1e-9));
  for (int i = 0; i < 40; ++i) EXPECT_TRUE(std::isfinite(opt->nominal_controls()[i]));
}

std::string create_error(const ControllerSettings& s) {
  std::string err;
  auto opt = Optimizer::create(s, di_pipeline(), &err);
  EXPECT_FALSE(opt) << "accepted";
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  return err;
}

TEST(AdaptiveTemperature, BadSettingsAreOneLineErrors) {
  ControllerSettings s = settings(64, 1.0);
  s.temperature = Temperature::kAdaptive;
  for (double bad : {0.0, -0.5, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    s.ess_target = bad;
    const std::string e = create_error(s);
    EXPECT_NE(e.find("controller.ess_target"), std::string::npos) << e;
    EXPECT_NE(e.find("(0, 1]"), std::string::npos) << e;
  }
  s.ess_target = 1.0;  // the upper end is allowed
  std::string err;
  EXPECT_TRUE(Optimizer::create(s, di_pipeline(), &err)) << err;
  s.lambda_min = 10.0;
  s.lambda_max = 10.0;
  EXPECT_NE(create_error(s).find("lambda_min < lambda_max"), std::string::npos);
  s.lambda_max = std::numeric_limits<double>::infinity();
  EXPECT_NE(create_error(s).find("lambda_max"), std::string::npos);
  s = settings(64, 1.0);
  s.temperature = static_cast<Temperature>(7);
  EXPECT_NE(create_error(s).find("controller.temperature: value 7 is not one of fixed, adaptive"), std::string::npos);
}

ConfigError parse_error(const std::string& controller) {
  const std::string text = "controller:\n" + controller +
                           "dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\n";
  try {
    parse_pipeline(text, "inline.yaml", {});
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed without an error:\n" << text;
  return ConfigError({}, "", "");
}

TEST(AdaptiveTemperature, YamlErrorsNameTheirPosition) {
  ConfigError e = parse_error("  temperature: adaptive\n  ess_target: 1.5\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:15: controller.ess_target: value 1.5 is out of range (0, 1]");
  e = parse_error("  ess_target: 0\n");
  EXPECT_EQ(e.mark().line, 2);
  EXPECT_EQ(e.key_path(), "controller.ess_target");
  e = parse_error("  temperature: adaptiv\n");
  EXPECT_EQ(e.mark().line, 2);
  EXPECT_EQ(e.mark().column, 16);
  EXPECT_NE(e.cause().find("{fixed, adaptive}"), std::string::npos) << e.cause();
  e = parse_error("  temperature: adaptive\n  lambda_min: 5\n  lambda_max: 1\n");
  EXPECT_EQ(e.mark().line, 1);
  EXPECT_EQ(e.key_path(), "controller");
  EXPECT_NE(e.cause().find("lambda_min 5 and lambda_max 1"), std::string::npos) << e.cause();
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  const PipelineConfig c = parse_pipeline(
      "controller:\n  temperature: adaptive\n  ess_target: 0.02\n  lambda_min: 0.5\n  lambda_max: 1000\n"
      "dynamics:\n  plugin: double_integrator\ncosts:\n  - plugin: quadratic_goal\n",
      "inline.yaml", {});
  EXPECT_EQ(c.controller.temperature, Temperature::kAdaptive);
  EXPECT_EQ(c.controller.ess_target, 0.02);
  EXPECT_EQ(c.controller.lambda_min, 0.5);
  EXPECT_EQ(c.controller.lambda_max, 1000.0);
}

}  // namespace
