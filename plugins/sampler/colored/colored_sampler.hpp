// Colored exploration noise: per control j, a power-law process with power
// spectral density ~ 1/f^beta_j along the horizon (beta 0 = white, 1 = pink,
// 2 = brown / random walk), scaled so that every step has the standard
// deviation sigma_j.
//
// Construction (Kasdin 1995, "Discrete simulation of colored noise and
// stochastic processes and 1/f^alpha power law noise generation"): the white
// normals z(t) of the project's Philox stream (mppi/philox.hpp, the same
// counters as the `gaussian` sampler) pass through the causal fractional
// integration filter (1 - B)^(-beta/2), whose impulse response is
//     h_0 = 1,   h_s = h_{s-1} (s - 1 + beta/2) / s,
//     y(t) = sum_{s=0..t} h_s z(t - s).
// Normalisation: Var y(t) = sum_{s<=t} h_s^2 (it grows with t for beta >= 1),
// so eps(t) = sigma sqrt(scale) y(t) / sqrt(sum_{s<=t} h_s^2) has the
// marginal variance sigma^2 scale at every step: covariance() is
// diag(sigma^2) as for the `gaussian` sampler, and only the correlation
// along the horizon changes. A channel with beta = 0 gets exactly the
// `gaussian` sampler's numbers for the same sigma.
//
// Cost: O(T^2 / 2) multiply-adds per colored channel and rollout (the filter
// is applied in place, from the last step backwards).
//
// sample() colours the first T steps, T the horizon given at init (the
// optimizer's); the device half builds its tables for DeviceBatch::horizon.
#pragma once

#include <memory>
#include <vector>

#include "mppi/sampler.hpp"

namespace mppi::plugins {

/// The filter tables of one colored channel for a horizon of T steps.
struct ColoredTables {
  std::vector<float> h;  ///< impulse response h_0..h_{T-1}
  std::vector<float> c;  ///< per step: sigma sqrt(scale) / sqrt(sum_{s<=t} h_s^2)
};
/// Builds the tables in double, rounded once to float (host and device use the same floats).
ColoredTables colored_tables(double beta, double sigma_scaled, int T);

class ColoredSampler : public Sampler {
 public:
  std::vector<double> covariance() const override;
  void set_scale(double s) override;
  void sample(const NoiseKey& key, const BatchView<float>& eps) const override;

  /// Direct configuration (tests, embedding) without the YAML path.
  void configure(std::vector<double> sigma, std::vector<double> exponents, int horizon);
  int horizon() const { return T_; }

#ifdef MPPI_PLUGIN_HAS_CUDA
  SamplerCuda* cuda() override;  // colored_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare();
  std::vector<double> sigma_;
  std::vector<double> beta_;
  int n_ = 0;
  int T_ = 0;
  std::vector<float> sd_;                 // scaled standard deviations (white channels)
  std::vector<int> colored_;              // per control: 1 if beta > 0
  std::vector<ColoredTables> tables_;     // per control (empty for white ones)
  friend class ColoredSamplerCuda;
  std::unique_ptr<SamplerCuda> cuda_;
};

}  // namespace mppi::plugins
