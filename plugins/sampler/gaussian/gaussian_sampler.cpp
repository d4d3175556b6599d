#include "gaussian_sampler.hpp"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

void GaussianSampler::on_declare_parameters(ParameterDeclarer& p) {
  p.add("sigma", &sigma_, std::vector<double>{})
      .at_least(0.0)
      .describe("standard deviation of each control's noise (diagonal Sigma = diag(sigma^2)); "
                "give this or `covariance`");
  p.add("covariance", &cov_, Matrix{})
      .describe("full covariance Sigma (nu x nu, symmetric positive definite); alternative to sigma");
  p.add("mean", &mean_, std::vector<double>{}).describe("noise mean per control (default zeros)");
}

bool GaussianSampler::on_validate(std::string* error) const {
  if (sigma_.empty() && cov_.empty()) {
    *error = "give either `sigma` (one standard deviation per control) or `covariance`";
    return false;
  }
  if (!sigma_.empty() && !cov_.empty()) {
    *error = "give only one of `sigma` and `covariance`, not both";
    return false;
  }
  for (std::size_t i = 0; i < sigma_.size(); ++i)
    if (!(sigma_[i] > 0) || !std::isfinite(sigma_[i])) {
      *error = fmt::format("sigma[{}] = {} must be positive", i, sigma_[i]);
      return false;
    }
  const std::size_t n = sigma_.empty() ? cov_.size() : sigma_.size();
  for (std::size_t r = 0; r < cov_.size(); ++r)
    if (cov_[r].size() != n) {
      *error = fmt::format("covariance must be square: row {} has {} entries, expected {}", r,
                           cov_[r].size(), n);
      return false;
    }
  if (!mean_.empty() && mean_.size() != n) {
    *error = fmt::format("mean has {} entries but the noise has {} controls", mean_.size(), n);
    return false;
  }
  return true;
}

void GaussianSampler::configure_diagonal(std::vector<double> sigma, std::vector<double> mean) {
  sigma_ = std::move(sigma);
  cov_.clear();
  mean_ = std::move(mean);
  prepare();
}

void GaussianSampler::configure_covariance(Matrix covariance, std::vector<double> mean) {
  cov_ = std::move(covariance);
  sigma_.clear();
  mean_ = std::move(mean);
  prepare();
}

void GaussianSampler::on_init(const InitContext& ctx) {
  prepare();
  if (ctx.dynamics && ctx.dynamics->nu() != n_)
    throw PluginError(fmt::format("the noise has {} controls but dynamics '{}' has {}; give {} sigma values",
                                  n_, ctx.dynamics->instance_name(), ctx.dynamics->nu(),
                                  ctx.dynamics->nu()));
}

void GaussianSampler::prepare() {
  diagonal_ = cov_.empty();
  n_ = static_cast<int>(diagonal_ ? sigma_.size() : cov_.size());
  if (n_ > kMaxControlDim)
    throw PluginError(fmt::format("{} controls exceed the maximum of {}", n_, kMaxControlDim));
  if (!diagonal_) {
    Eigen::MatrixXd S(n_, n_);
    for (int i = 0; i < n_; ++i) {
      if (static_cast<int>(cov_[i].size()) != n_) throw PluginError("covariance must be square");
      for (int j = 0; j < n_; ++j) S(i, j) = cov_[i][j];
    }
    if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + S.cwiseAbs().maxCoeff()))
      throw PluginError("covariance is not symmetric");
    Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (llt.info() != Eigen::Success)
      throw PluginError("covariance is not positive definite; check the matrix (variances on the diagonal)");
    // A diagonal matrix given in full form takes the fast path too.
    bool diag = true;
    for (int i = 0; i < n_; ++i)
      for (int j = 0; j < n_; ++j)
        if (i != j && S(i, j) != 0.0) diag = false;
    if (diag) {
      diagonal_ = true;
      sigma_.assign(n_, 0.0);
      for (int i = 0; i < n_; ++i) sigma_[i] = std::sqrt(S(i, i));
      cov_.clear();
    } else {
      const Eigen::MatrixXd Lm = llt.matrixL();
      chol_unscaled_.assign(static_cast<std::size_t>(n_) * n_, 0.0);
      for (int i = 0; i < n_; ++i)
        for (int j = 0; j <= i; ++j) chol_unscaled_[static_cast<std::size_t>(i) * n_ + j] = Lm(i, j);
    }
  }
  mu_.assign(n_, 0.f);
  for (int i = 0; i < n_ && i < static_cast<int>(mean_.size()); ++i) mu_[i] = static_cast<float>(mean_[i]);
  set_scale(scale_);
}

void GaussianSampler::set_scale(double s) {
  scale_ = s;
  const double root = std::sqrt(s);
  if (diagonal_) {
    sd_.assign(n_, 0.f);
    for (int i = 0; i < n_; ++i) sd_[i] = static_cast<float>(sigma_[i] * root);
  } else {
    chol_.assign(chol_unscaled_.size(), 0.f);
    for (std::size_t i = 0; i < chol_.size(); ++i) chol_[i] = static_cast<float>(chol_unscaled_[i] * root);
  }
}

std::vector<double> GaussianSampler::covariance() const {
  std::vector<double> c(static_cast<std::size_t>(n_) * n_, 0.0);
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j)
      c[static_cast<std::size_t>(i) * n_ + j] =
          diagonal_ ? (i == j ? sigma_[i] * sigma_[i] : 0.0) : cov_[i][j];
  return c;
}

// The block fill, compiled twice (AVX2 and the x86-64 baseline) and picked at
// load time by the CPU: the same IEEE operations lane by lane (no FMA), so
// both give bit-identical numbers.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__)
#define MPPI_GAUSSIAN_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MPPI_GAUSSIAN_CLONES
#endif

MPPI_GAUSSIAN_CLONES
void gaussian_fill(const NoiseKey& key, const BatchView<float>& eps, bool diagonal, const float* sd,
                   const float* mu, const float* chol) {
  constexpr int N = 32;  // lanes per Philox batch (the optimizer's block size)
  const int nu = eps.dim;
  const int chunks = (nu + 3) / 4;
  alignas(64) float z[kMaxControlDim + 4][N];
  for (int l0 = 0; l0 < eps.lanes; l0 += N) {
    const int nl = eps.lanes - l0 < N ? eps.lanes - l0 : N;
    const std::uint32_t k0 = static_cast<std::uint32_t>(key.first_rollout + l0);
    for (int t = 0; t < eps.steps; ++t) {
      for (int c = 0; c < chunks; ++c)
        philox::normals_lanes<N>(key.seed, key.iteration, k0, static_cast<std::uint32_t>(t),
                                 static_cast<std::uint32_t>(c),
                                 reinterpret_cast<float(*)[N]>(&z[4 * c][0]));
      if (diagonal) {
        for (int j = 0; j < nu; ++j) {
          float* out = eps.at(t, j) + l0;
          const float s = sd[j], m = mu[j];
          const float* zj = z[j];
          if (nl == N) {
            for (int l = 0; l < N; ++l) out[l] = m + s * zj[l];
          } else {
            for (int l = 0; l < nl; ++l) out[l] = m + s * zj[l];
          }
        }
      } else {
        for (int i = 0; i < nu; ++i) {
          float* out = eps.at(t, i) + l0;
          float acc[N];
          const float m = mu[i];
          for (int l = 0; l < N; ++l) acc[l] = m;
          for (int j = 0; j <= i; ++j) {
            const float lij = chol[static_cast<std::size_t>(i) * nu + j];
            const float* zj = z[j];
            for (int l = 0; l < N; ++l) acc[l] += lij * zj[l];
          }
          for (int l = 0; l < nl; ++l) out[l] = acc[l];
        }
      }
    }
  }
}

void GaussianSampler::sample(const NoiseKey& key, const BatchView<float>& eps) const {
  gaussian_fill(key, eps, diagonal_, sd_.data(), mu_.data(), chol_.data());
}

}  // namespace mppi::plugins
