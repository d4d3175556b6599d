// The `colored` sampler: marginal moments at every step, the spectrum's slope
// against the exponent, white channels equal to the `gaussian` sampler,
// determinism and independence of the block split, bad parameters (one line,
// with the YAML position), the registry's suggestion for a misspelt name, and
// CPU/GPU parity (skipped visibly without a device).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "colored_sampler.hpp"
#include "common/registry_options.hpp"
#include "common/sampler_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "mppi/registry.hpp"

using mppi::plugins::ColoredSampler;
using mppi_test::at;
using mppi_test::draw;

namespace {

// Average periodogram of channel j (Hann window), frequencies 0..T/2.
std::vector<double> periodogram(const std::vector<float>& eps, int K, int T, int nu, int j) {
  const double pi = 3.14159265358979323846;
  std::vector<double> P(T / 2 + 1, 0.0), w(T);
  for (int t = 0; t < T; ++t) w[t] = 0.5 - 0.5 * std::cos(2 * pi * t / (T - 1));
  std::vector<double> x(T);
  for (int k = 0; k < K; ++k) {
    for (int t = 0; t < T; ++t) x[t] = w[t] * at(eps, K, nu, t, j, k);
    for (int f = 0; f <= T / 2; ++f) {
      double re = 0, im = 0;
      for (int t = 0; t < T; ++t) {
        re += x[t] * std::cos(2 * pi * f * t / T);
        im -= x[t] * std::sin(2 * pi * f * t / T);
      }
      P[f] += (re * re + im * im) / K;
    }
  }
  return P;
}

// Least-squares slope of log P against log f over [f0, f1].
double loglog_slope(const std::vector<double>& P, int f0, int f1) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const int n = f1 - f0 + 1;
  for (int f = f0; f <= f1; ++f) {
    const double x = std::log(double(f)), y = std::log(P[f]);
    sx += x; sy += y; sxx += x * x; sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST(ColoredSampler, EveryStepHasTheConfiguredMeanAndVariance) {
  const int K = 8192, T = 40, nu = 3;
  ColoredSampler s;
  s.configure({0.5, 2.0, 1.0}, {1.0, 2.0, 0.5}, T);
  const auto eps = draw(s, 7, 3, K, T, nu);
  for (int j = 0; j < nu; ++j) {
    const double sd = std::vector<double>{0.5, 2.0, 1.0}[j];
    for (int t : {0, 1, 5, 20, T - 1}) {
      const auto m = mppi_test::moments(eps, K, nu, t, j, 0, K);
      // standard errors: sd / sqrt(K) for the mean, sd^2 sqrt(2 / K) for the variance
      EXPECT_NEAR(m.mean, 0.0, 5 * sd / std::sqrt(K)) << "j " << j << " t " << t;
      EXPECT_NEAR(m.var / (sd * sd), 1.0, 5 * std::sqrt(2.0 / K)) << "j " << j << " t " << t;
    }
  }
  const auto c = s.covariance();
  EXPECT_DOUBLE_EQ(c[0], 0.25);
  EXPECT_DOUBLE_EQ(c[4], 4.0);
  EXPECT_DOUBLE_EQ(c[1], 0.0);
}

TEST(ColoredSampler, SpectrumSlopeFollowsTheExponent) {
  const int K = 1024, T = 128;
  const std::vector<double> betas{0.0, 0.5, 1.0, 1.5, 2.0};
  const int nu = static_cast<int>(betas.size());
  ColoredSampler s;
  s.configure(std::vector<double>(nu, 1.0), betas, T);
  const auto eps = draw(s, 21, 0, K, T, nu);
  double prev = 1.0;
  for (int j = 0; j < nu; ++j) {
    const auto P = periodogram(eps, K, T, nu, j);
    const double slope = loglog_slope(P, 2, T / 4);
    std::printf("[ colored  ] beta %.1f: spectrum slope %.3f over f = 2..%d of %d\n", betas[j], slope, T / 4, T);
    EXPECT_NEAR(slope, -betas[j], 0.2) << "beta " << betas[j];
    EXPECT_LT(slope, prev) << "steeper with a larger exponent";
    prev = slope;
  }
}

TEST(ColoredSampler, WhiteChannelsAreTheGaussianSamplersNumbers) {
  const int K = 100, T = 12, nu = 3;
  ColoredSampler c;
  c.configure({1.0, 0.3, 2.0}, {0.0, 1.0, 0.0}, T);
  mppi::plugins::GaussianSampler g;
  g.configure_diagonal({1.0, 0.3, 2.0});
  c.set_scale(2.5);
  g.set_scale(2.5);
  const auto a = draw(c, 5, 9, K, T, nu), b = draw(g, 5, 9, K, T, nu);
  long same = 0, n = 0;
  for (int t = 0; t < T; ++t)
    for (int k = 0; k < K; ++k) {
      for (int j : {0, 2}) {
        EXPECT_EQ(at(a, K, nu, t, j, k), at(b, K, nu, t, j, k));
        ++n;
      }
      if (t > 0) same += at(a, K, nu, t, 1, k) == at(b, K, nu, t, 1, k);
    }
  EXPECT_LT(same, K / 10) << "the colored channel differs from white noise after step 0";
}

TEST(ColoredSampler, DeterministicAndIndependentOfTheBlockSplit) {
  const int K = 77, T = 20, nu = 2;
  ColoredSampler s;
  s.configure({1.0, 0.5}, {1.0, 2.0}, T);
  const auto a = draw(s, 11, 4, K, T, nu);
  const auto b = mppi_test::draw_in_blocks(s, 11, 4, K, T, nu);
  const auto c = draw(s, 11, 4, K, T, nu);
  const auto d = draw(s, 11, 5, K, T, nu);
  const auto e = draw(s, 12, 4, K, T, nu);
  int diff_it = 0, diff_seed = 0;
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      for (int k = 0; k < K; ++k) {
        ASSERT_EQ(at(a, K, nu, t, j, k), at(b, K, nu, t, j, k));
        ASSERT_EQ(at(a, K, nu, t, j, k), at(c, K, nu, t, j, k));
        diff_it += at(a, K, nu, t, j, k) != at(d, K, nu, t, j, k);
        diff_seed += at(a, K, nu, t, j, k) != at(e, K, nu, t, j, k);
      }
  EXPECT_GT(diff_it, T * nu * K * 9 / 10);
  EXPECT_GT(diff_seed, T * nu * K * 9 / 10);
}

TEST(ColoredSampler, PartialBlocksGiveTheFullBlocksNumbers) {
  // A full block of 32 lanes takes the two-steps-per-pass filter, a partial
  // one the single-step loop: the same sums in the same order.
  const int T = 23, nu = 2;
  ColoredSampler s;
  s.configure({1.0, 0.5}, {1.0, 2.0}, T);
  std::vector<float> full(static_cast<std::size_t>(T) * nu * 32, 0.f), part(full.size(), 0.f);
  s.sample(mppi::NoiseKey{3, 1, 64}, mppi::BatchView<float>{full.data(), T, nu, 32, 32});
  s.sample(mppi::NoiseKey{3, 1, 64}, mppi::BatchView<float>{part.data(), T, nu, 31, 32});
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      for (int l = 0; l < 31; ++l)
        ASSERT_EQ(full[(std::size_t(t) * nu + j) * 32 + l], part[(std::size_t(t) * nu + j) * 32 + l]) << t;
}

TEST(ColoredSampler, BadParametersAreOneLineErrorsAtTheirYamlPosition) {
  auto error = [](const std::string& params) {
    ColoredSampler s;
    const std::string e = mppi_test::configure_yaml(s, "  plugin: colored\n  params:\n" + params);
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    return e;
  };
  EXPECT_EQ(error("    sigma: [1.0, 1.0]\n    exponents: [1.0, 0.0]\n"), "");
  std::string e = error("    sigma: [1.0, 1.0]\n    exponents: [1.0, 3.5]\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;  // the exponents line
  EXPECT_NE(e.find("exponents"), std::string::npos) << e;
  EXPECT_NE(e.find("3.5"), std::string::npos) << e;
  e = error("    sigma: [1.0, 1.0]\n    exponents: [-1, 0]\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;
  e = error("    sigma: [1.0, 1.0]\n    exponents: [1.0]\n");
  EXPECT_NE(e.find("exponents has 1 entries but sigma has 2"), std::string::npos) << e;
  e = error("    sigma: [1.0, 1.0]\n    exponent: [1.0, 1.0]\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("exponents"), std::string::npos) << "suggests the declared name: " << e;
  e = error("    sigma: [1.0, 0.0]\n    exponents: [1, 1]\n");
  EXPECT_NE(e.find("sigma[1] = 0 must be positive"), std::string::npos) << e;
  e = error("    exponents: [1, 1]\n");
  EXPECT_NE(e.find("sigma"), std::string::npos) << e;
}

TEST(ColoredSampler, RegistrySuggestsTheNameOfAMisspeltSampler) {
  mppi::Registry reg(mppi_test::build_tree_only());
  std::string why;
  auto p = reg.create("colord", mppi::PluginKind::kSampler, &why);
  EXPECT_EQ(p, nullptr);
  EXPECT_NE(why.find("did you mean 'colored'"), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  auto q = reg.create("colored", mppi::PluginKind::kSampler, &why);
  EXPECT_NE(q, nullptr) << why;
}

TEST(ColoredSampler, CudaParity) {
  REQUIRE_SAMPLER_DEVICE();
#ifdef MPPI_PLUGIN_HAS_CUDA
  const int K = 1000, T = 33, nu = 4;
  ColoredSampler s;
  s.configure({1.0, 0.2, 3.0, 0.5}, {0.0, 1.0, 2.0, 0.7}, T);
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
  std::printf("[ colored  ] %ld of %ld values bit-identical, worst rel diff %.3g\n", exact, n, worst);
  EXPECT_LT(worst, 1e-6);
#endif
}
