// A mixture of Gaussian exploration distributions over the rollouts.
//
// Component 0 (the rest of the rollouts) is the `gaussian` sampler's
// zero-mean noise around the nominal sequence u: eps = sigma sqrt(scale) z,
// with the same Philox numbers. Each further component i owns a fixed share
// of the K rollouts, a contiguous range at the end (component 1 the last
// round(shares[1] K) rollouts, component 2 the ones before, ...; rollout 0
// always belongs to component 0), and draws
//     mode `nominal`:  v = u + m_i + c_i sigma sqrt(scale) z   (offset around the nominal)
//     mode `absolute`: v =     m_i + c_i sigma sqrt(scale) z   (around a fixed sequence)
// with m_i = means[i] held over the horizon (e.g. zero velocities = braking,
// the hover thrust) and c_i = sigma_scales[i] (0: exactly m_i). The sampler
// returns eps = v - u, computed as (m_i + c_i sigma sqrt(scale) z) - u.
//
// An absolute component needs the nominal sequence: NoiseKey::nominal on the
// CPU, the u of SamplerCuda::enqueue_sample_perturbed() on the GPU. Where the
// caller gives none (NoiseKey::nominal null, SamplerCuda::enqueue_sample()),
// its rollouts are drawn around the nominal with no offset,
// eps = c_i sigma sqrt(scale) z.
//
// covariance() is component 0's diag(sigma^2).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/sampler.hpp"

namespace mppi::plugins {

class MixtureSampler : public Sampler {
 public:
  static constexpr int kMaxComponents = 8;  ///< besides component 0

  std::vector<double> covariance() const override;
  void set_scale(double s) override;
  void sample(const NoiseKey& key, const BatchView<float>& eps) const override;

  struct Component {
    double share = 0;
    std::string mode = "nominal";     ///< "nominal" or "absolute"
    std::vector<double> mean;         ///< nu values, held over the horizon
    double sigma_scale = 1.0;
  };
  /// Direct configuration (tests, embedding): sigma of component 0, the others, K.
  void configure(std::vector<double> sigma, const std::vector<Component>& components, int rollouts);
  /// The component that rollout k belongs to (0 .. components).
  int component_of(int k) const;
  /// The rollouts [lo, hi) of component i >= 1.
  int first_rollout_of(int i) const { return lo_[i]; }
  int end_rollout_of(int i) const { return hi_[i]; }
  int components() const { return m_; }

#ifdef MPPI_PLUGIN_HAS_CUDA
  SamplerCuda* cuda() override;  // mixture_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare();
  std::vector<double> sigma_;
  std::vector<double> shares_;
  std::vector<std::string> modes_;
  Matrix means_;
  std::vector<double> sigma_scales_;
  int n_ = 0;   // controls
  int m_ = 0;   // components besides 0
  int K_ = 0;
  std::vector<int> lo_, hi_;  // component i >= 1 owns rollouts [lo_[i], hi_[i])
  // Per component c = 0..m (row-major, kMaxControlDim wide): scaled sd, mean, absolute flag.
  std::vector<float> sd_, mu_;
  std::vector<float> absolute_;
  bool any_absolute_ = false;
  friend class MixtureSamplerCuda;
  std::unique_ptr<SamplerCuda> cuda_;
};

}  // namespace mppi::plugins
