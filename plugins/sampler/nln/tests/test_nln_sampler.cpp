// The `nln` sampler (log-MPPI's normal-log-normal noise): the moments of the
// log-normal factor (through log|eps|) and of the product, the published
// parameters, the exp() it evaluates, the normal factor against the
// `gaussian` sampler, determinism, bad parameters and CPU/GPU parity
// (skipped visibly without a device).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/sampler_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "nln_math.hpp"
#include "nln_sampler.hpp"

using mppi::plugins::NlnSampler;
using mppi_test::at;
using mppi_test::draw;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kEulerGamma = 0.57721566490153286;
}  // namespace

TEST(NlnSampler, ExpMatchesTheLibraryToAFewUlp) {
  double worst = 0;
  for (int i = -4000; i <= 4000; ++i) {
    const float x = i * 0.0217f;
    const double ref = std::exp(double(x));
    worst = std::max(worst, std::abs(mppi::nln::exp_unit(x) - ref) / ref);
  }
  EXPECT_LT(worst, 3e-7);
  EXPECT_EQ(mppi::nln::exp_unit(0.f), 1.0f);
  EXPECT_TRUE(std::isfinite(mppi::nln::exp_unit(1e9f)));
  EXPECT_GT(mppi::nln::exp_unit(-1e9f), 0.f);
}

TEST(NlnSampler, PublishedParametersFromLogVariance) {
  NlnSampler s;
  s.configure({0.05, 0.1}, 0.1);
  EXPECT_NEAR(s.log_mean(0), std::exp(0.05), 1e-15);
  EXPECT_NEAR(s.log_sigma(1), std::sqrt(std::exp(0.1) * (std::exp(0.1) - 1.0)), 1e-15);
  const auto c = s.covariance();
  EXPECT_DOUBLE_EQ(c[0], 0.05 * 0.05);
  EXPECT_DOUBLE_EQ(c[3], 0.1 * 0.1);
}

TEST(NlnSampler, LogNormalFactorAndProductHaveTheirMoments) {
  const int K = 4096, T = 32, nu = 2;
  const double sd[2] = {0.5, 2.0}, mu[2] = {1.0513, -0.3}, sl[2] = {0.3409, 0.8};
  NlnSampler s;
  s.configure({sd[0], sd[1]}, {mu[0], mu[1]}, {sl[0], sl[1]});
  s.set_scale(1.5);
  const auto eps = draw(s, 3, 8, K, T, nu);
  for (int j = 0; j < nu; ++j) {
    double m1 = 0, m2 = 0, lm = 0, lv = 0;
    const double n = double(K) * T;
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < K; ++k) {
        const double e = at(eps, K, nu, t, j, k);
        const double le = std::log(std::abs(e));
        m1 += e; m2 += e * e; lm += le; lv += le * le;
      }
    m1 /= n; m2 /= n; lm /= n; lv = lv / n - lm * lm;
    const double root = sd[j] * std::sqrt(1.5);
    // log|eps| = log(sd) + log|z1| + (mu + s z2): mean and variance of both parts
    EXPECT_NEAR(lm, std::log(root) + mu[j] - 0.5 * (kEulerGamma + std::log(2.0)), 0.02) << j;
    EXPECT_NEAR(lv, kPi * kPi / 8 + sl[j] * sl[j], 0.05 * (kPi * kPi / 8 + sl[j] * sl[j])) << j;
    const double second = root * root * std::exp(2 * mu[j] + 2 * sl[j] * sl[j]);
    EXPECT_NEAR(m2 / second, 1.0, j == 0 ? 0.03 : 0.15) << j;
    EXPECT_NEAR(m1, 0.0, 5 * std::sqrt(second / n)) << j;
  }
}

TEST(NlnSampler, NormalFactorIsTheGaussianSamplersNumbers) {
  const int K = 70, T = 9, nu = 5;
  NlnSampler s;
  s.configure({1, 2, 3, 4, 5}, std::vector<double>(5, 0.0), std::vector<double>(5, 0.0));  // factor exp(0) = 1
  mppi::plugins::GaussianSampler g;
  g.configure_diagonal({1, 2, 3, 4, 5});
  const auto a = draw(s, 1, 2, K, T, nu), b = draw(g, 1, 2, K, T, nu);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
}

TEST(NlnSampler, DeterministicAndIndependentOfTheBlockSplit) {
  const int K = 90, T = 11, nu = 3;
  NlnSampler s;
  s.configure({1, 0.5, 0.2}, 0.1);
  const auto a = draw(s, 4, 1, K, T, nu), b = mppi_test::draw_in_blocks(s, 4, 1, K, T, nu);
  const auto c = draw(s, 4, 2, K, T, nu);
  int diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i], b[i]) << i;
    diff += a[i] != c[i];
  }
  EXPECT_GT(diff, K * T * nu * 9 / 10);
}

TEST(NlnSampler, BadParametersAreOneLineErrorsAtTheirYamlPosition) {
  auto error = [](const std::string& params) {
    NlnSampler s;
    const std::string e = mppi_test::configure_yaml(s, "  plugin: nln\n  params:\n" + params);
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    return e;
  };
  EXPECT_EQ(error("    sigma: [0.05, 0.05]\n"), "");
  EXPECT_EQ(error("    sigma: [0.05, 0.05]\n    log_mean: [0, 0]\n    log_sigma: [0.5, 0.5]\n"), "");
  std::string e = error("    sigma: [0.05, 0.05]\n    log_variance: -0.1\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("log_variance"), std::string::npos) << e;
  e = error("    sigma: [0.05, 0.05]\n    log_sigma: [0.5, -1]\n    log_mean: [0, 0]\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;
  e = error("    sigma: [0.05, 0.05]\n    log_mean: [0, 0]\n");
  EXPECT_NE(e.find("give both `log_mean` and `log_sigma`"), std::string::npos) << e;
  e = error("    sigma: [0.05, 0.05]\n    log_mean: [0]\n    log_sigma: [1]\n");
  EXPECT_NE(e.find("one per control"), std::string::npos) << e;
  e = error("    sigma: [0.05, -1]\n");
  EXPECT_NE(e.find("samplers.yaml:4:"), std::string::npos) << e;
}

TEST(NlnSampler, CudaParity) {
  REQUIRE_SAMPLER_DEVICE();
#ifdef MPPI_PLUGIN_HAS_CUDA
  const int K = 1000, T = 17, nu = 5;
  NlnSampler s;
  s.configure({1.0, 0.2, 3.0, 0.5, 0.05}, 0.1);
  s.set_scale(2.0);
  const auto cpu = draw(s, 99, 5, K, T, nu);
  std::string err;
  const auto gpu = mppi_test::draw_cuda(s, 99, 5, K, T, nu, &err);
  ASSERT_FALSE(gpu.empty()) << err;
  long exact = 0, n = 0;
  double worst = 0;
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      for (int k = 0; k < K; ++k) {
        const float a = at(cpu, K, nu, t, j, k), g = at(gpu, K, nu, t, j, k);
        worst = std::max(worst, double(std::abs(a - g)) / (1.0 + std::abs(a)));
        exact += a == g;
        ++n;
      }
  std::printf("[ nln      ] %ld of %ld values bit-identical, worst rel diff %.3g\n", exact, n, worst);
  EXPECT_LT(worst, 1e-6);
#endif
}
