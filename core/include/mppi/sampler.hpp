// mppi/sampler.hpp - exploration noise.
//
// The sampler draws the perturbations du(t, k) for a block of rollouts. Noise
// must be a pure function of (seed, iteration, rollout index, step) so that
// results do not depend on how rollouts are split across threads, and so that
// the CUDA path can draw exactly the same numbers (Philox4x32-10, see
// mppi/philox.hpp). The core reads covariance() to form R = lambda Sigma^-1.
#pragma once

#include <cstdint>
#include <vector>

#include "mppi/cuda.hpp"
#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

struct NoiseKey {
  std::uint64_t seed = 0;
  std::uint64_t iteration = 0;
  int first_rollout = 0;  ///< global index of lane 0 of the block
  /// The nominal sequence u the noise is added to (T x nu, one row per step),
  /// for samplers that draw some rollouts around another sequence (the
  /// `mixture` sampler's absolute components); null when the caller does not
  /// give it (such a sampler then draws those rollouts around the nominal).
  const float* nominal = nullptr;
};

class Sampler : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kSampler; }

  /// Covariance Sigma of the exploration noise (nu x nu, row-major) as
  /// configured; the core scales it by nu when the Williams convention is chosen.
  virtual std::vector<double> covariance() const = 0;

  /// Set by the core before use: overall scale of the covariance (1 or nu).
  virtual void set_scale(double covariance_scale) { scale_ = covariance_scale; }

  /// Hot path. Fill eps (steps == T, dim == nu) for the block.
  virtual void sample(const NoiseKey& key, const BatchView<float>& eps) const = 0;

  virtual SamplerCuda* cuda() { return nullptr; }
  bool has_cuda() const override { return const_cast<Sampler*>(this)->cuda() != nullptr; }

 protected:
  double scale_ = 1.0;
};

}  // namespace mppi
