// GPU half of the mixture sampler: one thread per (rollout, step), the CPU
// path's Philox counters and per-component arithmetic, so both backends draw
// bit-identical numbers. enqueue_sample() has no nominal sequence (absolute
// components get no offset, as on the CPU without NoiseKey::nominal);
// enqueue_sample_perturbed() has it and places them.
#include <cuda_runtime.h>

#include <memory>

#include "mixture_sampler.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

namespace {

constexpr int kC = MixtureSampler::kMaxComponents + 1;

struct MixParams {
  float sd[kC * kMaxControlDim];
  float mu[kC * kMaxControlDim];
  int absolute[kC];
  int lo[kC], hi[kC];
  int m;
  int nu;
};

template <bool kPerturb>
__global__ void mixture_kernel(DeviceBatch b, const MixParams p, const float* __restrict__ u, bool nominal,
                               float* __restrict__ out_v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  const int nu = p.nu;
  const long long s = b.stride;
  float* out = out_v + static_cast<long long>(t) * nu * s + k;
  if (kPerturb) {
    if (k >= b.stride) return;
    if (k >= b.rollouts || (k == 0 && nominal)) {
      for (int j = 0; j < nu; ++j) out[j * s] = u[t * nu + j];
      return;
    }
  }
  if (k >= b.rollouts) return;
  int c = 0;
  for (int i = 1; i <= p.m; ++i)
    if (k >= p.lo[i] && k < p.hi[i]) c = i;
  const bool placed = p.absolute[c] && kPerturb;  // an absolute component with the nominal at hand
  const bool offset = !p.absolute[c] || kPerturb;
  const float ab = placed ? 1.f : 0.f;
  float z[kMaxControlDim + 4];
  const int chunks = (nu + 3) / 4;
  for (int q = 0; q < chunks; ++q)
    philox::normals4(b.iter->seed, b.iter->iteration, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(q), &z[4 * q]);
  for (int j = 0; j < nu; ++j) {
    const float m = offset ? p.mu[c * kMaxControlDim + j] : 0.f;
    const float e = __fadd_rn(m, __fmul_rn(p.sd[c * kMaxControlDim + j], z[j]));
    const float uj = kPerturb ? u[t * nu + j] : 0.f;
    const float eps = __fsub_rn(e, __fmul_rn(ab, uj));
    out[j * s] = kPerturb ? __fadd_rn(eps, uj) : eps;
  }
}

}  // namespace

class MixtureSamplerCuda final : public SamplerCuda {
 public:
  explicit MixtureSamplerCuda(const MixtureSampler* s) : s_(s) {}
  void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    mixture_kernel<false><<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, params(), nullptr, false, eps);
  }
  bool counter_based() const override { return true; }
  bool can_sample_perturbed() const override { return true; }
  void enqueue_sample_perturbed(const DeviceBatch& b, const float* u, bool nominal_rollout, float* v,
                                CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.stride + threads - 1) / threads, b.horizon);
    mixture_kernel<true><<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, params(), u, nominal_rollout, v);
  }

 private:
  // Constant over the run: frozen into the graph at capture.
  MixParams params() const {
    MixParams p{};
    p.m = s_->m_;
    p.nu = s_->n_;
    for (int c = 0; c <= p.m; ++c) {
      p.absolute[c] = s_->absolute_[c] != 0.f ? 1 : 0;
      p.lo[c] = s_->lo_[c];
      p.hi[c] = s_->hi_[c];
      for (int j = 0; j < kMaxControlDim; ++j) {
        p.sd[c * kMaxControlDim + j] = s_->sd_[static_cast<std::size_t>(c) * kMaxControlDim + j];
        p.mu[c * kMaxControlDim + j] = s_->mu_[static_cast<std::size_t>(c) * kMaxControlDim + j];
      }
    }
    return p;
  }
  const MixtureSampler* s_;
};

SamplerCuda* MixtureSampler::cuda() {
  if (!cuda_) cuda_ = std::make_unique<MixtureSamplerCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
