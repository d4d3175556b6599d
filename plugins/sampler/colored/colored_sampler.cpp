#include "colored_sampler.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

namespace {
constexpr double kMaxExponent = 3.0;
}

ColoredTables colored_tables(double beta, double sigma_scaled, int T) {
  ColoredTables tb;
  tb.h.assign(T, 0.f);
  tb.c.assign(T, 0.f);
  double h = 1.0, sum2 = 0.0;
  for (int s = 0; s < T; ++s) {
    if (s > 0) h *= (s - 1 + 0.5 * beta) / s;
    sum2 += h * h;
    tb.h[s] = static_cast<float>(h);
    tb.c[s] = static_cast<float>(sigma_scaled / std::sqrt(sum2));
  }
  return tb;
}

void ColoredSampler::on_declare_parameters(ParameterDeclarer& p) {
  p.add("sigma", &sigma_, std::vector<double>{})
      .at_least(0.0)
      .unit("control units")
      .describe("standard deviation of each control's noise at every step (the marginal Sigma = diag(sigma^2))");
  p.add("exponents", &beta_, std::vector<double>{})
      .range(0.0, kMaxExponent)
      .describe("power-law exponent beta per control: power spectral density ~ 1/f^beta along the "
                "horizon; 0 white, 1 pink, 2 brown (random walk); one value per sigma");
}

bool ColoredSampler::on_validate(std::string* error) const {
  if (sigma_.empty()) {
    *error = "give `sigma`, one standard deviation per control";
    return false;
  }
  for (std::size_t i = 0; i < sigma_.size(); ++i)
    if (!(sigma_[i] > 0) || !std::isfinite(sigma_[i])) {
      *error = fmt::format("sigma[{}] = {} must be positive", i, sigma_[i]);
      return false;
    }
  if (beta_.size() != sigma_.size()) {
    *error = fmt::format("exponents has {} entries but sigma has {}; give one exponent per control "
                         "(0 for white noise)", beta_.size(), sigma_.size());
    return false;
  }
  for (std::size_t i = 0; i < beta_.size(); ++i)
    if (!(beta_[i] >= 0.0 && beta_[i] <= kMaxExponent)) {
      *error = fmt::format("exponents[{}] = {} is outside [0, {}]", i, beta_[i], kMaxExponent);
      return false;
    }
  return true;
}

void ColoredSampler::configure(std::vector<double> sigma, std::vector<double> exponents, int horizon) {
  sigma_ = std::move(sigma);
  beta_ = std::move(exponents);
  if (horizon <= 0) throw PluginError("the horizon T must be positive");
  T_ = horizon;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare();
}

void ColoredSampler::on_init(const InitContext& ctx) {
  if (ctx.horizon <= 0) throw PluginError("the horizon T is not known (InitContext::horizon is 0)");
  T_ = ctx.horizon;
  prepare();
  if (ctx.dynamics && ctx.dynamics->nu() != n_)
    throw PluginError(fmt::format("the noise has {} controls but dynamics '{}' has {}; give {} sigma values "
                                  "and exponents", n_, ctx.dynamics->instance_name(), ctx.dynamics->nu(),
                                  ctx.dynamics->nu()));
}

void ColoredSampler::prepare() {
  n_ = static_cast<int>(sigma_.size());
  if (n_ > kMaxControlDim)
    throw PluginError(fmt::format("{} controls exceed the maximum of {}", n_, kMaxControlDim));
  colored_.assign(n_, 0);
  for (int j = 0; j < n_; ++j) colored_[j] = beta_[j] > 0.0 ? 1 : 0;
  set_scale(scale_);
}

void ColoredSampler::set_scale(double s) {
  scale_ = s;
  const double root = std::sqrt(s);
  sd_.assign(n_, 0.f);
  tables_.assign(n_, ColoredTables{});
  for (int j = 0; j < n_; ++j) {
    sd_[j] = static_cast<float>(sigma_[j] * root);
    if (colored_[j]) tables_[j] = colored_tables(beta_[j], sigma_[j] * root, T_);
  }
}

std::vector<double> ColoredSampler::covariance() const {
  std::vector<double> c(static_cast<std::size_t>(n_) * n_, 0.0);
  for (int i = 0; i < n_; ++i) c[static_cast<std::size_t>(i) * n_ + i] = sigma_[i] * sigma_[i];
  return c;
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__)
#define MPPI_COLORED_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MPPI_COLORED_CLONES
#endif

namespace {

// In place, from the last step back: eps(t) = c_t sum_{s<=t} h_s z(t - s)
// for the nl lanes of a block (z(t') for t' <= t is still unchanged). Full
// blocks compute two output steps per pass (twice the independent sums, each
// summed in the order s = 0..t like the single-step loop and the GPU).
template <int N>
inline __attribute__((always_inline)) void filter_lanes(const BatchView<float>& eps, int j, int l0, int nl,
                                                        int steps, const float* h, const float* c) {
  int t = steps - 1;
  if (nl == N) {
    for (; t >= 1; t -= 2) {
      float a[N], b[N];
      for (int l = 0; l < N; ++l) { a[l] = 0.f; b[l] = 0.f; }
      for (int s = 0; s < t; ++s) {
        const float hs = h[s];
        const float* za = eps.at(t - s, j) + l0;
        const float* zb = eps.at(t - 1 - s, j) + l0;
        for (int l = 0; l < N; ++l) {
          a[l] += hs * za[l];
          b[l] += hs * zb[l];
        }
      }
      const float ht = h[t];
      const float* z0 = eps.at(0, j) + l0;
      for (int l = 0; l < N; ++l) a[l] += ht * z0[l];
      float* oa = eps.at(t, j) + l0;
      float* ob = eps.at(t - 1, j) + l0;
      const float ca = c[t], cb = c[t - 1];
      for (int l = 0; l < N; ++l) {
        oa[l] = ca * a[l];
        ob[l] = cb * b[l];
      }
    }
  }
  for (; t >= 0; --t) {
    float acc[N];
    for (int l = 0; l < N; ++l) acc[l] = 0.f;
    for (int s = 0; s <= t; ++s) {
      const float hs = h[s];
      const float* z = eps.at(t - s, j) + l0;
      for (int l = 0; l < nl; ++l) acc[l] += hs * z[l];
    }
    float* out = eps.at(t, j) + l0;
    const float ct = c[t];
    for (int l = 0; l < nl; ++l) out[l] = ct * acc[l];
  }
}

}  // namespace

// The same IEEE operations lane by lane in both clones (no FMA).
MPPI_COLORED_CLONES
void colored_fill(const NoiseKey& key, const BatchView<float>& eps, const float* sd, const int* colored,
                  const ColoredTables* tables, int tables_steps) {
  constexpr int N = 32;
  const int nu = eps.dim;
  const int chunks = (nu + 3) / 4;
  alignas(64) float z[kMaxControlDim + 4][N];
  for (int l0 = 0; l0 < eps.lanes; l0 += N) {
    const int nl = eps.lanes - l0 < N ? eps.lanes - l0 : N;
    const std::uint32_t k0 = static_cast<std::uint32_t>(key.first_rollout + l0);
    // 1. the white normals (colored channels keep z, white ones are scaled).
    for (int t = 0; t < eps.steps; ++t) {
      for (int c = 0; c < chunks; ++c)
        philox::normals_lanes<N>(key.seed, key.iteration, k0, static_cast<std::uint32_t>(t),
                                 static_cast<std::uint32_t>(c), reinterpret_cast<float(*)[N]>(&z[4 * c][0]));
      for (int j = 0; j < nu; ++j) {
        float* out = eps.at(t, j) + l0;
        const float* zj = z[j];
        if (colored[j]) {
          for (int l = 0; l < nl; ++l) out[l] = zj[l];
        } else {
          const float s = sd[j];
          for (int l = 0; l < nl; ++l) out[l] = 0.f + s * zj[l];
        }
      }
    }
    // 2. the power-law filter of each colored channel.
    const int steps = eps.steps < tables_steps ? eps.steps : tables_steps;
    for (int j = 0; j < nu; ++j)
      if (colored[j]) filter_lanes<N>(eps, j, l0, nl, steps, tables[j].h.data(), tables[j].c.data());
  }
}

void ColoredSampler::sample(const NoiseKey& key, const BatchView<float>& eps) const {
  colored_fill(key, eps, sd_.data(), colored_.data(), tables_.data(), T_);
}

}  // namespace mppi::plugins
