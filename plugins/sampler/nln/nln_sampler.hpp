// Normal-log-normal exploration noise, the sampling distribution of log-MPPI
// (Mohamed, Yin and Liu, "Autonomous navigation of AGVs in unknown cluttered
// environments: log-MPPI control strategy", IEEE RA-L 2022): per control j
//     eps_j = sigma_j sqrt(scale) z1 * exp(mu_ln + s_ln z2),   z1, z2 ~ N(0, 1),
// the product of a zero-mean normal and a log-normal factor. z1 uses the
// `gaussian` sampler's Philox counters (chunks 0 .. ceil(nu/4) - 1), z2 the
// next ceil(nu/4) chunks of the same (rollout, step, iteration).
//
// The log-normal factor's parameters follow log-MPPI's rule: mu_ln and s_ln
// are the mean and standard deviation of a log-normal whose logarithm is
// N(0, v),
//     mu_ln = exp(v / 2),   s_ln = sqrt(exp(v) (exp(v) - 1)),
// with v = `log_variance` (0.1 in the published implementation); or given
// directly per control (`log_mean`, `log_sigma`). Moments: E eps = 0,
// E eps^2 = sigma^2 scale exp(2 mu_ln + 2 s_ln^2); log|eps| has mean
// log(sigma sqrt(scale)) + mu_ln - (gamma + ln 2)/2 and variance pi^2/8 + s_ln^2.
// covariance() is the normal factor's diag(sigma^2) (the Sigma of log-MPPI's
// control cost R = lambda Sigma^-1), not the product's second moment.
#pragma once

#include <memory>
#include <vector>

#include "mppi/sampler.hpp"

namespace mppi::plugins {

class NlnSampler : public Sampler {
 public:
  std::vector<double> covariance() const override;
  void set_scale(double s) override;
  void sample(const NoiseKey& key, const BatchView<float>& eps) const override;

  /// Direct configuration: the log-normal factor from log-MPPI's rule with variance v.
  void configure(std::vector<double> sigma, double log_variance);
  /// Direct configuration: the log-normal factor's mu_ln, s_ln per control.
  void configure(std::vector<double> sigma, std::vector<double> log_mean, std::vector<double> log_sigma);
  double log_mean(int j) const { return mu_ln_[j]; }
  double log_sigma(int j) const { return s_ln_[j]; }

#ifdef MPPI_PLUGIN_HAS_CUDA
  SamplerCuda* cuda() override;  // nln_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare();
  std::vector<double> sigma_;
  double log_variance_ = 0.1;
  std::vector<double> log_mean_, log_sigma_;  // as given (empty: the rule)
  int n_ = 0;
  std::vector<double> mu_ln_, s_ln_;  // in use
  std::vector<float> sd_, muf_, sf_;
  friend class NlnSamplerCuda;
  std::unique_ptr<SamplerCuda> cuda_;
};

}  // namespace mppi::plugins
