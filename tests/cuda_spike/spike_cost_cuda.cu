// Spike cost plugin, GPU half: one thread per (t, k); the goal is read from the
// core's IterationBlock at replay time (graph arguments are frozen).
#include <cuda_runtime.h>

#include "mppi/cuda.hpp"
#include "spike_model.hpp"

namespace mppi_spike {
namespace {

__global__ void cost_kernel(mppi::DeviceBatch b, const float* __restrict__ x, double weight, float wv,
                            float terminal, double* __restrict__ out, double* __restrict__ term) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;  // 0..T-1 running (x[t+1]); T: terminal (x[T])
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  const float gx = b.iter->reference.position[0], gy = b.iter->reference.position[1];
  const float* xt = x + static_cast<long long>(t == b.horizon ? b.horizon : t + 1) * kNx * s + k;
  const float q = cost(xt[0], xt[s], xt[2 * s], xt[3 * s], gx, gy, wv);
  if (t < b.horizon) out[t * s + k] += weight * static_cast<double>(q);
  else term[k] += weight * static_cast<double>(terminal * q);
}

class SpikeCostCuda final : public mppi::CostCuda {
 public:
  SpikeCostCuda(float wv, float terminal) : wv_(wv), terminal_(terminal) {}
  void enqueue_cost(const mppi::DeviceBatch& b, const float* x, const float* v, double weight,
                    double* out, double* terminal, mppi::CudaStream stream) override {
    (void)v;
    const int threads = 128;
    dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    cost_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, x, weight, wv_, terminal_, out,
                                                                         terminal);
  }

 private:
  float wv_, terminal_;
};

}  // namespace

mppi::CostCuda* make_cost_cuda(float wv, float terminal) { return new SpikeCostCuda(wv, terminal); }

}  // namespace mppi_spike
