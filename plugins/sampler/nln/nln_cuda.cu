// GPU half of the nln sampler: one thread per (rollout, step), the CPU path's
// Philox counters (z1 in chunks 0.., z2 in the next ones) and its exp
// arithmetic (nln_math.hpp), so both backends draw bit-identical numbers.
#include <cuda_runtime.h>

#include <memory>

#include "mppi/philox.hpp"
#include "nln_math.hpp"
#include "nln_sampler.hpp"

namespace mppi::plugins {

namespace {

struct NlnParams {
  float sd[kMaxControlDim];
  float mu[kMaxControlDim];
  float sl[kMaxControlDim];
  int nu;
};

__global__ void nln_kernel(DeviceBatch b, NlnParams p, float* __restrict__ eps) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  const std::uint64_t seed = b.iter->seed, iteration = b.iter->iteration;
  const int nu = p.nu;
  const long long s = b.stride;
  float z[kMaxControlDim + 4], w[kMaxControlDim + 4];
  const int chunks = (nu + 3) / 4;
  for (int c = 0; c < chunks; ++c) {
    philox::normals4(seed, iteration, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(c), &z[4 * c]);
    philox::normals4(seed, iteration, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(chunks + c), &w[4 * c]);
  }
  float* out = eps + static_cast<long long>(t) * nu * s + k;
  for (int j = 0; j < nu; ++j) {
    const float e = __fadd_rn(0.f, __fmul_rn(p.sd[j], z[j]));
    out[j * s] = __fmul_rn(e, nln::exp_unit(__fadd_rn(p.mu[j], __fmul_rn(p.sl[j], w[j]))));
  }
}

}  // namespace

class NlnSamplerCuda final : public SamplerCuda {
 public:
  explicit NlnSamplerCuda(const NlnSampler* s) : s_(s) {}
  void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) override {
    NlnParams p{};
    p.nu = s_->n_;
    for (int j = 0; j < p.nu; ++j) {
      p.sd[j] = s_->sd_[j];
      p.mu[j] = s_->muf_[j];
      p.sl[j] = s_->sf_[j];
    }
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    nln_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, p, eps);
  }
  // Philox counters of (seed, iteration, rollout, step), parameters frozen at capture.
  bool counter_based() const override { return true; }

 private:
  const NlnSampler* s_;
};

SamplerCuda* NlnSampler::cuda() {
  if (!cuda_) cuda_ = std::make_unique<NlnSamplerCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
