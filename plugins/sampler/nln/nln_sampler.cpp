#include "nln_sampler.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/philox.hpp"
#include "nln_math.hpp"

namespace mppi::plugins {

void NlnSampler::on_declare_parameters(ParameterDeclarer& p) {
  p.add("sigma", &sigma_, std::vector<double>{})
      .at_least(0.0)
      .unit("control units")
      .describe("standard deviation of each control's normal factor (Sigma = diag(sigma^2) of the control cost)");
  p.add("log_variance", &log_variance_, 0.1)
      .range(0.0, 4.0)
      .describe("v of log-MPPI's rule for the log-normal factor: mu_ln = exp(v/2), s_ln = sqrt(exp(v) (exp(v) - 1)) "
                "(0.1 in the published implementation); ignored when log_mean and log_sigma are given");
  p.add("log_mean", &log_mean_, std::vector<double>{})
      .range(-10.0, 10.0)
      .describe("mean mu_ln of the log of the log-normal factor, per control (with log_sigma; default: the rule)");
  p.add("log_sigma", &log_sigma_, std::vector<double>{})
      .range(0.0, 3.0)
      .describe("standard deviation s_ln of the log of the log-normal factor, per control (with log_mean)");
}

bool NlnSampler::on_validate(std::string* error) const {
  if (sigma_.empty()) {
    *error = "give `sigma`, one standard deviation per control";
    return false;
  }
  for (std::size_t i = 0; i < sigma_.size(); ++i)
    if (!(sigma_[i] > 0) || !std::isfinite(sigma_[i])) {
      *error = fmt::format("sigma[{}] = {} must be positive", i, sigma_[i]);
      return false;
    }
  if (log_mean_.empty() != log_sigma_.empty()) {
    *error = "give both `log_mean` and `log_sigma` (per control), or neither (log-MPPI's rule from log_variance)";
    return false;
  }
  if (!log_mean_.empty() && (log_mean_.size() != sigma_.size() || log_sigma_.size() != sigma_.size())) {
    *error = fmt::format("log_mean has {} and log_sigma {} entries but sigma has {}; give one per control",
                         log_mean_.size(), log_sigma_.size(), sigma_.size());
    return false;
  }
  return true;
}

void NlnSampler::configure(std::vector<double> sigma, double log_variance) {
  sigma_ = std::move(sigma);
  log_variance_ = log_variance;
  log_mean_.clear();
  log_sigma_.clear();
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare();
}

void NlnSampler::configure(std::vector<double> sigma, std::vector<double> log_mean, std::vector<double> log_sigma) {
  sigma_ = std::move(sigma);
  log_mean_ = std::move(log_mean);
  log_sigma_ = std::move(log_sigma);
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare();
}

void NlnSampler::on_init(const InitContext& ctx) {
  prepare();
  if (ctx.dynamics && ctx.dynamics->nu() != n_)
    throw PluginError(fmt::format("the noise has {} controls but dynamics '{}' has {}; give {} sigma values", n_,
                                  ctx.dynamics->instance_name(), ctx.dynamics->nu(), ctx.dynamics->nu()));
}

void NlnSampler::prepare() {
  n_ = static_cast<int>(sigma_.size());
  if (n_ > kMaxControlDim)
    throw PluginError(fmt::format("{} controls exceed the maximum of {}", n_, kMaxControlDim));
  mu_ln_.assign(n_, 0.0);
  s_ln_.assign(n_, 0.0);
  const double v = log_variance_;
  for (int j = 0; j < n_; ++j) {
    if (log_mean_.empty()) {
      mu_ln_[j] = std::exp(0.5 * v);
      s_ln_[j] = std::sqrt(std::exp(v) * (std::exp(v) - 1.0));
    } else {
      mu_ln_[j] = log_mean_[j];
      s_ln_[j] = log_sigma_[j];
    }
  }
  muf_.assign(n_, 0.f);
  sf_.assign(n_, 0.f);
  for (int j = 0; j < n_; ++j) {
    muf_[j] = static_cast<float>(mu_ln_[j]);
    sf_[j] = static_cast<float>(s_ln_[j]);
  }
  set_scale(scale_);
}

void NlnSampler::set_scale(double s) {
  scale_ = s;
  const double root = std::sqrt(s);
  sd_.assign(n_, 0.f);
  for (int j = 0; j < n_; ++j) sd_[j] = static_cast<float>(sigma_[j] * root);
}

std::vector<double> NlnSampler::covariance() const {
  std::vector<double> c(static_cast<std::size_t>(n_) * n_, 0.0);
  for (int i = 0; i < n_; ++i) c[static_cast<std::size_t>(i) * n_ + i] = sigma_[i] * sigma_[i];
  return c;
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__)
#define MPPI_NLN_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MPPI_NLN_CLONES
#endif

// The same IEEE operations lane by lane in both clones (no FMA).
MPPI_NLN_CLONES
void nln_fill(const NoiseKey& key, const BatchView<float>& eps, const float* sd, const float* mu, const float* sl) {
  constexpr int N = 32;
  const int nu = eps.dim;
  const int chunks = (nu + 3) / 4;
  alignas(64) float z[kMaxControlDim + 4][N];
  alignas(64) float w[kMaxControlDim + 4][N];
  for (int l0 = 0; l0 < eps.lanes; l0 += N) {
    const int nl = eps.lanes - l0 < N ? eps.lanes - l0 : N;
    const std::uint32_t k0 = static_cast<std::uint32_t>(key.first_rollout + l0);
    for (int t = 0; t < eps.steps; ++t) {
      for (int c = 0; c < chunks; ++c) {
        philox::normals_lanes<N>(key.seed, key.iteration, k0, static_cast<std::uint32_t>(t),
                                 static_cast<std::uint32_t>(c), reinterpret_cast<float(*)[N]>(&z[4 * c][0]));
        philox::normals_lanes<N>(key.seed, key.iteration, k0, static_cast<std::uint32_t>(t),
                                 static_cast<std::uint32_t>(chunks + c),
                                 reinterpret_cast<float(*)[N]>(&w[4 * c][0]));
      }
      for (int j = 0; j < nu; ++j) {
        float* out = eps.at(t, j) + l0;
        const float s = sd[j], m = mu[j], g = sl[j];
        float y[N];
        for (int l = 0; l < N; ++l) y[l] = (0.f + s * z[j][l]) * nln::exp_unit(m + g * w[j][l]);
        for (int l = 0; l < nl; ++l) out[l] = y[l];
      }
    }
  }
}

void NlnSampler::sample(const NoiseKey& key, const BatchView<float>& eps) const {
  nln_fill(key, eps, sd_.data(), muf_.data(), sf_.data());
}

}  // namespace mppi::plugins
