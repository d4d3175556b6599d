// Gaussian exploration noise: eps = mean + sqrt(scale) * L z, Sigma = L L',
// z from the project's Philox stream (mppi/philox.hpp). Diagonal fast path.
#pragma once

#include <memory>
#include <vector>

#include "mppi/sampler.hpp"

namespace mppi::plugins {

class GaussianSampler : public Sampler {
 public:
  std::vector<double> covariance() const override;
  void set_scale(double s) override;
  void sample(const NoiseKey& key, const BatchView<float>& eps) const override;

  // Direct configuration (tests, embedding) without the YAML path.
  void configure_diagonal(std::vector<double> sigma, std::vector<double> mean = {});
  void configure_covariance(Matrix covariance, std::vector<double> mean = {});

#ifdef MPPI_PLUGIN_HAS_CUDA
  SamplerCuda* cuda() override;  // gaussian_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare();
  std::vector<double> sigma_;   // standard deviations (diagonal form)
  Matrix cov_;                  // full covariance (alternative)
  std::vector<double> mean_;
  int n_ = 0;
  bool diagonal_ = true;
  std::vector<double> chol_unscaled_;  // n x n lower factor of Sigma (row-major)
  std::vector<float> chol_;     // the same scaled by sqrt(scale)
  std::vector<float> sd_;       // diagonal: scaled standard deviations
  std::vector<float> mu_;
  friend class GaussianSamplerCuda;
  std::unique_ptr<SamplerCuda> cuda_;  // GPU half (gaussian_cuda.cu), made on first use
};

}  // namespace mppi::plugins
