#include "mixture_sampler.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

void MixtureSampler::on_declare_parameters(ParameterDeclarer& p) {
  p.add("sigma", &sigma_, std::vector<double>{})
      .at_least(0.0)
      .unit("control units")
      .describe("standard deviation of each control's noise (component 0, around the nominal; "
                "Sigma = diag(sigma^2) of the control cost)");
  p.add("shares", &shares_, std::vector<double>{})
      .range(0.0, 1.0)
      .size_range(1, kMaxComponents)
      .describe("share of the K rollouts drawn from each further component (the rest: component 0)");
  p.add("modes", &modes_, std::vector<std::string>{})
      .choices({"nominal", "absolute"})
      .describe("per component: `nominal` v = u + mean + noise, `absolute` v = mean + noise (a fixed sequence "
                "such as braking or hover); default all `nominal`");
  p.add("means", &means_, Matrix{})
      .unit("control units")
      .describe("per component one row of nu controls held over the horizon (the offset, or the absolute "
                "sequence); default zeros");
  p.add("sigma_scales", &sigma_scales_, std::vector<double>{})
      .range(0.0, 10.0)
      .describe("per component: its noise standard deviation as a multiple of sigma (0: exactly the mean); "
                "default 1");
}

bool MixtureSampler::on_validate(std::string* error) const {
  if (sigma_.empty()) {
    *error = "give `sigma`, one standard deviation per control";
    return false;
  }
  for (std::size_t i = 0; i < sigma_.size(); ++i)
    if (!(sigma_[i] > 0) || !std::isfinite(sigma_[i])) {
      *error = fmt::format("sigma[{}] = {} must be positive", i, sigma_[i]);
      return false;
    }
  const std::size_t m = shares_.size();
  if (m == 0) {
    *error = "give `shares`, the fraction of the rollouts of each further component";
    return false;
  }
  double sum = 0;
  for (double s : shares_) sum += s;
  if (!(sum < 1.0)) {
    *error = fmt::format("the shares add up to {}; they must leave some rollouts to component 0 (sum < 1)", sum);
    return false;
  }
  auto per_component = [&](const char* name, std::size_t n) {
    if (n != 0 && n != m) {
      *error = fmt::format("{} has {} entries but shares has {}; give one per component", name, n, m);
      return false;
    }
    return true;
  };
  if (!per_component("modes", modes_.size()) || !per_component("means", means_.size()) ||
      !per_component("sigma_scales", sigma_scales_.size()))
    return false;
  for (std::size_t i = 0; i < means_.size(); ++i) {
    if (means_[i].size() != sigma_.size()) {
      *error = fmt::format("means row {} has {} entries but sigma has {}; give one value per control", i,
                           means_[i].size(), sigma_.size());
      return false;
    }
    for (std::size_t j = 0; j < means_[i].size(); ++j)
      if (!std::isfinite(means_[i][j])) {
        *error = fmt::format("means[{}][{}] is not finite", i, j);
        return false;
      }
  }
  return true;
}

void MixtureSampler::configure(std::vector<double> sigma, const std::vector<Component>& components, int rollouts) {
  sigma_ = std::move(sigma);
  shares_.clear();
  modes_.clear();
  means_.clear();
  sigma_scales_.clear();
  for (const auto& c : components) {
    shares_.push_back(c.share);
    modes_.push_back(c.mode);
    means_.push_back(c.mean.empty() ? std::vector<double>(sigma_.size(), 0.0) : c.mean);
    sigma_scales_.push_back(c.sigma_scale);
  }
  K_ = rollouts;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare();
}

void MixtureSampler::on_init(const InitContext& ctx) {
  if (ctx.rollouts <= 0) throw PluginError("the number of rollouts K is not known (InitContext::rollouts is 0)");
  K_ = ctx.rollouts;
  prepare();
  if (ctx.dynamics && ctx.dynamics->nu() != n_)
    throw PluginError(fmt::format("the noise has {} controls but dynamics '{}' has {}; give {} sigma values", n_,
                                  ctx.dynamics->instance_name(), ctx.dynamics->nu(), ctx.dynamics->nu()));
  if (any_absolute_ && logger())
    logger()->info(fmt::format("{}: absolute components are placed where the optimizer passes the nominal "
                               "sequence (NoiseKey::nominal: the CPU backend without a parameterization, the fused CUDA "
                               "sampler); elsewhere their rollouts "
                               "are drawn around the nominal without offset", ctx.instance));
}

void MixtureSampler::prepare() {
  n_ = static_cast<int>(sigma_.size());
  m_ = static_cast<int>(shares_.size());
  if (n_ > kMaxControlDim)
    throw PluginError(fmt::format("{} controls exceed the maximum of {}", n_, kMaxControlDim));
  if (m_ > kMaxComponents)
    throw PluginError(fmt::format("{} components exceed the maximum of {}", m_, kMaxComponents));
  lo_.assign(m_ + 1, 0);
  hi_.assign(m_ + 1, 0);
  int end = K_;
  for (int i = 1; i <= m_; ++i) {
    const int count = static_cast<int>(std::floor(shares_[i - 1] * K_ + 0.5));
    if (count < 1)
      throw PluginError(fmt::format("shares[{}] = {} of K = {} rollouts is no rollout; raise the share to at "
                                    "least {:.3g}", i - 1, shares_[i - 1], K_, 0.5 / K_));
    hi_[i] = end;
    lo_[i] = end - count;
    end = lo_[i];
  }
  if (end < 1)
    throw PluginError(fmt::format("the shares leave no rollout to component 0 at K = {}", K_));
  absolute_.assign(m_ + 1, 0.f);
  any_absolute_ = false;
  for (int i = 1; i <= m_; ++i)
    if (!modes_.empty() && modes_[i - 1] == "absolute") {
      absolute_[i] = 1.f;
      any_absolute_ = true;
    }
  set_scale(scale_);
}

void MixtureSampler::set_scale(double s) {
  scale_ = s;
  const double root = std::sqrt(s);
  sd_.assign(static_cast<std::size_t>(m_ + 1) * kMaxControlDim, 0.f);
  mu_.assign(sd_.size(), 0.f);
  for (int c = 0; c <= m_; ++c)
    for (int j = 0; j < n_; ++j) {
      const double scale_c = c == 0 || sigma_scales_.empty() ? 1.0 : sigma_scales_[c - 1];
      sd_[static_cast<std::size_t>(c) * kMaxControlDim + j] = static_cast<float>(scale_c * sigma_[j] * root);
      mu_[static_cast<std::size_t>(c) * kMaxControlDim + j] =
          c == 0 || means_.empty() ? 0.f : static_cast<float>(means_[c - 1][j]);
    }
}

int MixtureSampler::component_of(int k) const {
  for (int i = 1; i <= m_; ++i)
    if (k >= lo_[i] && k < hi_[i]) return i;
  return 0;
}

std::vector<double> MixtureSampler::covariance() const {
  std::vector<double> c(static_cast<std::size_t>(n_) * n_, 0.0);
  for (int i = 0; i < n_; ++i) c[static_cast<std::size_t>(i) * n_ + i] = sigma_[i] * sigma_[i];
  return c;
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(__SANITIZE_THREAD__)
#define MPPI_MIXTURE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MPPI_MIXTURE_CLONES
#endif

namespace {
struct FillArgs {
  const float* sd;        // (m+1) x kMaxControlDim
  const float* mu;
  const float* absolute;  // m+1
  const int* lo;
  const int* hi;
  int m;
};
}  // namespace

// Per lane: eps = (mu_c + sd_c z) - a_c u, a_c = 1 for an absolute component
// when the nominal is given, else 0 (and mu_c = 0 for it). The same IEEE
// operations in both clones (no FMA).
MPPI_MIXTURE_CLONES
void mixture_fill(const NoiseKey& key, const BatchView<float>& eps, const FillArgs& a) {
  constexpr int N = 32;
  const int nu = eps.dim;
  const int chunks = (nu + 3) / 4;
  alignas(64) float z[kMaxControlDim + 4][N];
  alignas(64) float msd[kMaxControlDim][N];  // per lane: its component's scaled sd and mean
  alignas(64) float mmu[kMaxControlDim][N];
  alignas(64) float ab[N];
  for (int l0 = 0; l0 < eps.lanes; l0 += N) {
    const int nl = eps.lanes - l0 < N ? eps.lanes - l0 : N;
    const std::uint32_t k0 = static_cast<std::uint32_t>(key.first_rollout + l0);
    for (int l = 0; l < N; ++l) {
      const int k = key.first_rollout + l0 + l;
      int c = 0;
      for (int i = 1; i <= a.m; ++i)
        if (k >= a.lo[i] && k < a.hi[i]) c = i;
      const bool abs_c = a.absolute[c] != 0.f;
      // Without the nominal an absolute component has no offset and no subtraction.
      const bool offset = !abs_c || key.nominal;
      ab[l] = abs_c && key.nominal ? 1.f : 0.f;
      for (int j = 0; j < nu; ++j) {
        msd[j][l] = a.sd[c * kMaxControlDim + j];
        mmu[j][l] = offset ? a.mu[c * kMaxControlDim + j] : 0.f;
      }
    }
    for (int t = 0; t < eps.steps; ++t) {
      for (int c = 0; c < chunks; ++c)
        philox::normals_lanes<N>(key.seed, key.iteration, k0, static_cast<std::uint32_t>(t),
                                 static_cast<std::uint32_t>(c), reinterpret_cast<float(*)[N]>(&z[4 * c][0]));
      const float* ut = key.nominal ? key.nominal + static_cast<std::size_t>(t) * nu : nullptr;
      for (int j = 0; j < nu; ++j) {
        float* out = eps.at(t, j) + l0;
        const float uj = ut ? ut[j] : 0.f;
        float y[N];
        for (int l = 0; l < N; ++l) y[l] = (mmu[j][l] + msd[j][l] * z[j][l]) - ab[l] * uj;
        for (int l = 0; l < nl; ++l) out[l] = y[l];
      }
    }
  }
}

void MixtureSampler::sample(const NoiseKey& key, const BatchView<float>& eps) const {
  const FillArgs a{sd_.data(), mu_.data(), absolute_.data(), lo_.data(), hi_.data(), m_};
  mixture_fill(key, eps, a);
}

}  // namespace mppi::plugins
