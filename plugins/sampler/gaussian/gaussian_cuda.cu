// GPU half of the Gaussian sampler: one thread per (rollout, step), the same
// Philox counters and Box-Muller arithmetic as the CPU path (mppi/philox.hpp),
// so the uniforms are bit-identical and the normals agree to a few ulp.
#include <cuda_runtime.h>

#include <memory>

#include "gaussian_sampler.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

namespace {

struct NoiseParams {
  float sd[kMaxControlDim];                    // diagonal: scaled standard deviations
  float mu[kMaxControlDim];
  float chol[kMaxControlDim * kMaxControlDim];  // full: scaled lower factor, row-major
  int nu;
  int diagonal;
};

// With u (the fused path): out = eps + u_t for k < rollouts, u_t for lane 0
// when nominal and for the padded lanes (the core's perturb, eps never stored).
template <bool kPerturb>
__global__ void sample_kernel(DeviceBatch b, NoiseParams p, const float* __restrict__ u, bool nominal,
                              float* __restrict__ eps) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (kPerturb) {
    if (k >= b.stride) return;
    if (k >= b.rollouts || (k == 0 && nominal)) {
      float* out = eps + static_cast<long long>(t) * p.nu * b.stride + k;
      for (int j = 0; j < p.nu; ++j) out[j * static_cast<long long>(b.stride)] = u[t * p.nu + j];
      return;
    }
  }
  if (k >= b.rollouts) return;
  const std::uint64_t seed = b.iter->seed, iteration = b.iter->iteration;
  const int nu = p.nu;
  const long long s = b.stride;
  float z[kMaxControlDim + 4];
  const int chunks = (nu + 3) / 4;
  for (int c = 0; c < chunks; ++c)
    philox::normals4(seed, iteration, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(c), &z[4 * c]);
  float* out = eps + static_cast<long long>(t) * nu * s + k;
  const float* ut = kPerturb ? u + t * nu : nullptr;
  if (p.diagonal) {
    for (int j = 0; j < nu; ++j) {
      const float e = __fadd_rn(p.mu[j], __fmul_rn(p.sd[j], z[j]));
      out[j * s] = kPerturb ? __fadd_rn(e, ut[j]) : e;
    }
  } else {
    for (int i = 0; i < nu; ++i) {
      float acc = p.mu[i];
      for (int j = 0; j <= i; ++j) acc = __fadd_rn(acc, __fmul_rn(p.chol[i * nu + j], z[j]));
      out[i * s] = kPerturb ? __fadd_rn(acc, ut[i]) : acc;
    }
  }
}

}  // namespace

class GaussianSamplerCuda final : public SamplerCuda {
 public:
  explicit GaussianSamplerCuda(const GaussianSampler* s) : s_(s) {}
  void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    sample_kernel<false><<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, params(), nullptr, false, eps);
  }
  // Philox counters of (seed, iteration, rollout, step) and parameters frozen at capture.
  bool counter_based() const override { return true; }
  bool can_sample_perturbed() const override { return true; }
  void enqueue_sample_perturbed(const DeviceBatch& b, const float* u, bool nominal_rollout, float* v,
                                CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.stride + threads - 1) / threads, b.horizon);
    sample_kernel<true><<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, params(), u, nominal_rollout, v);
  }

 private:
  // Parameters are constant during a run: frozen into the graph at capture.
  NoiseParams params() const {
    NoiseParams p{};
    p.nu = s_->n_;
    p.diagonal = s_->diagonal_ ? 1 : 0;
    for (int j = 0; j < p.nu; ++j) {
      p.mu[j] = s_->mu_[j];
      if (p.diagonal) p.sd[j] = s_->sd_[j];
    }
    if (!p.diagonal)
      for (int i = 0; i < p.nu * p.nu; ++i) p.chol[i] = s_->chol_[i];
    return p;
  }
  const GaussianSampler* s_;
};

SamplerCuda* GaussianSampler::cuda() {
  if (!cuda_) cuda_ = std::make_unique<GaussianSamplerCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
