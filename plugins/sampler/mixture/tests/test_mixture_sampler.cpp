// The `mixture` sampler: each component's share of the rollouts, mean and
// variance (around the nominal, around an absolute sequence, with and
// without the nominal at hand), component 0 against the `gaussian` sampler,
// determinism and the block split, bad parameters (one line, YAML position)
// and CPU/GPU parity of both device paths (skipped visibly without a device).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "common/sampler_test_util.hpp"
#include "gaussian_sampler.hpp"
#include "mixture_sampler.hpp"

using mppi::plugins::MixtureSampler;
using mppi_test::at;
using mppi_test::draw;

namespace {

// sigma [1, 0.5]; 10 % around the nominal offset by [1, -1] at half the noise;
// 5 % braking: absolute [0, 0] without noise; 20 % hover-like: absolute [2, 0].
void make(MixtureSampler& s, int K) {
  s.configure({1.0, 0.5},
              {{0.10, "nominal", {1.0, -1.0}, 0.5}, {0.05, "absolute", {0.0, 0.0}, 0.0},
               {0.20, "absolute", {2.0, 0.0}, 1.0}},
              K);
}

std::vector<float> nominal_sequence(int T, int nu) {
  std::vector<float> u(static_cast<std::size_t>(T) * nu);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j) u[static_cast<std::size_t>(t) * nu + j] = 0.3f * t - 0.7f * j;
  return u;
}

}  // namespace

TEST(MixtureSampler, EachComponentHasItsShareOfTheRollouts) {
  const int K = 2000;
  MixtureSampler s;
  make(s, K);
  ASSERT_EQ(s.components(), 3);
  std::vector<int> count(4, 0);
  for (int k = 0; k < K; ++k) ++count[s.component_of(k)];
  EXPECT_EQ(count[1], 200);
  EXPECT_EQ(count[2], 100);
  EXPECT_EQ(count[3], 400);
  EXPECT_EQ(count[0], 1300);
  EXPECT_EQ(s.component_of(0), 0);
  EXPECT_EQ(s.first_rollout_of(1), 1800);
  EXPECT_EQ(s.end_rollout_of(1), 2000);
  EXPECT_EQ(s.end_rollout_of(2), 1800);
}

TEST(MixtureSampler, ComponentsHaveTheirMeansAndVariances) {
  const int K = 8000, T = 6, nu = 2;
  MixtureSampler s;
  make(s, K);
  const auto u = nominal_sequence(T, nu);
  const auto eps = draw(s, 17, 2, K, T, nu, u.data());
  const double sd[2] = {1.0, 0.5};
  for (int t : {0, 3, 5})
    for (int j = 0; j < nu; ++j) {
      const float ut = u[static_cast<std::size_t>(t) * nu + j];
      // component 0: zero mean, sigma^2
      auto m = mppi_test::moments(eps, K, nu, t, j, 1, s.first_rollout_of(3));
      const double n0 = s.first_rollout_of(3) - 1;
      EXPECT_NEAR(m.mean, 0.0, 5 * sd[j] / std::sqrt(n0));
      EXPECT_NEAR(m.var / (sd[j] * sd[j]), 1.0, 5 * std::sqrt(2.0 / n0));
      // component 1: offset [1, -1] around the nominal, (0.5 sigma)^2
      m = mppi_test::moments(eps, K, nu, t, j, s.first_rollout_of(1), K);
      const double s1 = 0.5 * sd[j];
      EXPECT_NEAR(m.mean, j == 0 ? 1.0 : -1.0, 5 * s1 / std::sqrt(1600.0));
      EXPECT_NEAR(m.var / (s1 * s1), 1.0, 5 * std::sqrt(2.0 / 1600));
      // component 2: exactly the braking sequence, v = eps + u = 0
      for (int k = s.first_rollout_of(2); k < s.end_rollout_of(2); ++k)
        ASSERT_NEAR(at(eps, K, nu, t, j, k) + ut, 0.0f, 1e-6f) << "k " << k;
      // component 3: v = eps + u around [2, 0] with sigma^2
      double mv = 0, mv2 = 0;
      for (int k = s.first_rollout_of(3); k < s.end_rollout_of(3); ++k) {
        const double v = at(eps, K, nu, t, j, k) + ut;
        mv += v;
        mv2 += v * v;
      }
      mv /= 1600;
      mv2 = mv2 / 1600 - mv * mv;
      EXPECT_NEAR(mv, j == 0 ? 2.0 : 0.0, 5 * sd[j] / std::sqrt(1600.0));
      EXPECT_NEAR(mv2 / (sd[j] * sd[j]), 1.0, 5 * std::sqrt(2.0 / 1600));
    }
}

TEST(MixtureSampler, WithoutTheNominalAbsoluteComponentsAreNoiseAroundIt) {
  const int K = 4000, T = 3, nu = 2;
  MixtureSampler s;
  make(s, K);
  const auto eps = draw(s, 17, 2, K, T, nu);  // NoiseKey::nominal null
  for (int j = 0; j < nu; ++j) {
    for (int k = s.first_rollout_of(2); k < s.end_rollout_of(2); ++k) ASSERT_EQ(at(eps, K, nu, 1, j, k), 0.0f);
    const auto m = mppi_test::moments(eps, K, nu, 1, j, s.first_rollout_of(3), s.end_rollout_of(3));
    EXPECT_NEAR(m.mean, 0.0, 0.15);
  }
  // the nominal-mode component keeps its offset
  EXPECT_NEAR(mppi_test::moments(eps, K, nu, 1, 0, s.first_rollout_of(1), K).mean, 1.0, 0.15);
}

TEST(MixtureSampler, ComponentZeroIsTheGaussianSamplersNumbers) {
  const int K = 300, T = 7, nu = 2;
  MixtureSampler s;
  make(s, K);
  mppi::plugins::GaussianSampler g;
  g.configure_diagonal({1.0, 0.5});
  s.set_scale(3.0);
  g.set_scale(3.0);
  const auto u = nominal_sequence(T, nu);
  const auto a = draw(s, 8, 8, K, T, nu, u.data()), b = draw(g, 8, 8, K, T, nu);
  for (int t = 0; t < T; ++t)
    for (int j = 0; j < nu; ++j)
      for (int k = 0; k < K; ++k)
        if (s.component_of(k) == 0) {
          ASSERT_EQ(at(a, K, nu, t, j, k), at(b, K, nu, t, j, k));
        }
}

TEST(MixtureSampler, DeterministicAndIndependentOfTheBlockSplit) {
  const int K = 250, T = 5, nu = 2;
  MixtureSampler s;
  make(s, K);
  const auto u = nominal_sequence(T, nu);
  const auto a = draw(s, 2, 3, K, T, nu, u.data()), b = mppi_test::draw_in_blocks(s, 2, 3, K, T, nu, u.data());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << i;
}

TEST(MixtureSampler, BadParametersAreOneLineErrorsAtTheirYamlPosition) {
  auto error = [](const std::string& params, int K = 100) {
    MixtureSampler s;
    const std::string e = mppi_test::configure_yaml(s, "  plugin: mixture\n  params:\n" + params, K);
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    return e;
  };
  const std::string sigma = "    sigma: [1.0, 0.5]\n";
  EXPECT_EQ(error(sigma + "    shares: [0.1, 0.05]\n    modes: [nominal, absolute]\n"
                          "    means: [[1, -1], [0, 0]]\n    sigma_scales: [0.5, 0]\n"), "");
  std::string e = error(sigma + "    shares: [0.1, 1.5]\n");
  EXPECT_NE(e.find("samplers.yaml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("shares"), std::string::npos) << e;
  e = error(sigma + "    shares: [0.6, 0.5]\n");
  EXPECT_NE(e.find("add up to 1.1"), std::string::npos) << e;
  e = error(sigma + "    shares: [0.1]\n    modes: [absolut]\n");
  EXPECT_NE(e.find("samplers.yaml:6:"), std::string::npos) << e;
  EXPECT_NE(e.find("absolute"), std::string::npos) << "names the choices: " << e;
  e = error(sigma + "    shares: [0.1, 0.1]\n    modes: [absolute]\n");
  EXPECT_NE(e.find("modes has 1 entries but shares has 2"), std::string::npos) << e;
  e = error(sigma + "    shares: [0.1]\n    means: [[1, 2, 3]]\n");
  EXPECT_NE(e.find("means row 0 has 3 entries but sigma has 2"), std::string::npos) << e;
  e = error(sigma + "    shares: [0.1]\n    sigma_scales: [-1]\n");
  EXPECT_NE(e.find("samplers.yaml:6:"), std::string::npos) << e;
  e = error(sigma + "    shares: [0.001]\n", 100);
  EXPECT_NE(e.find("is no rollout"), std::string::npos) << e;
  e = error(sigma);
  EXPECT_NE(e.find("shares"), std::string::npos) << e;
}

TEST(MixtureSampler, CudaParity) {
  REQUIRE_SAMPLER_DEVICE();
#ifdef MPPI_PLUGIN_HAS_CUDA
  const int K = 1000, T = 13, nu = 2;
  MixtureSampler s;
  make(s, K);
  s.set_scale(2.0);
  const auto u = nominal_sequence(T, nu);
  for (int perturbed = 0; perturbed < 2; ++perturbed) {
    auto cpu = draw(s, 99, 5, K, T, nu, perturbed ? u.data() : nullptr);
    std::string err;
    const auto gpu = mppi_test::draw_cuda(s, 99, 5, K, T, nu, &err, perturbed != 0, u, true);
    ASSERT_FALSE(gpu.empty()) << err;
    long exact = 0, n = 0;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int k = 0; k < K; ++k) {
          const float ut = u[static_cast<std::size_t>(t) * nu + j];
          const float a = perturbed ? (k == 0 ? ut : at(cpu, K, nu, t, j, k) + ut) : at(cpu, K, nu, t, j, k);
          const float g = at(gpu, K, nu, t, j, k);
          EXPECT_NEAR(a, g, 1e-6f * (1 + std::abs(a)));
          exact += a == g;
          ++n;
        }
    std::printf("[ mixture  ] %s: %ld of %ld values bit-identical\n", perturbed ? "perturbed (v)" : "eps", exact, n);
  }
#endif
}
