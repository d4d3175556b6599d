// Spike dynamics plugin, GPU half: clamp and rollout kernels, one thread per rollout.
#include <cuda_runtime.h>

#include "mppi/cuda.hpp"
#include "spike_model.hpp"

namespace mppi_spike {
namespace {

__global__ void clamp_kernel(int n_per_step, int stride, int rollouts, int steps, float amax, float* v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= rollouts) return;
  for (int r = 0; r < steps * n_per_step; ++r) {
    float* p = v + static_cast<long long>(r) * stride + k;
    *p = clampf(*p, -amax, amax);
  }
}

__global__ void rollout_kernel(mppi::DeviceBatch b, const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float xs[kNx], us[kNu], xo[kNx];
  for (int i = 0; i < kNx; ++i) { xs[i] = b.iter->x0[i]; x[i * s + k] = xs[i]; }
  for (int t = 0; t < b.horizon; ++t) {
    for (int j = 0; j < kNu; ++j) us[j] = v[(static_cast<long long>(t) * kNu + j) * s + k];
    step(xs, us, b.dt, xo);
    for (int i = 0; i < kNx; ++i) {
      xs[i] = xo[i];
      x[(static_cast<long long>(t + 1) * kNx + i) * s + k] = xo[i];
    }
  }
}

class SpikeDynamicsCuda final : public mppi::DynamicsCuda {
 public:
  explicit SpikeDynamicsCuda(float amax) : amax_(amax) {}
  void enqueue_clamp(const mppi::DeviceBatch& b, float* v, mppi::CudaStream stream) override {
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    clamp_kernel<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(kNu, b.stride, b.rollouts,
                                                                            b.horizon, amax_, v);
  }
  void enqueue_rollout(const mppi::DeviceBatch& b, const float* v, float* x, mppi::CudaStream stream) override {
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    rollout_kernel<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, v, x);
  }

 private:
  float amax_;
};

}  // namespace

mppi::DynamicsCuda* make_dynamics_cuda(float amax) { return new SpikeDynamicsCuda(amax); }

}  // namespace mppi_spike
