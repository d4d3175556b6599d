// Spike cost plugin, GPU half: one thread per (t, k); the goal comes from the
// part's refresh slice (written in before_replay() from the CPU half's
// reference, read by the kernel at replay time: graph arguments are frozen).
#include <cuda_runtime.h>

#include <string>

#include "mppi/cost.hpp"
#include "mppi/cuda.hpp"
#include "spike_model.hpp"

namespace mppi_spike {
namespace {

__global__ void cost_kernel(mppi::DeviceBatch b, const float* __restrict__ goal, const float* __restrict__ x,
                            double weight, float wv, float terminal, double* __restrict__ out,
                            double* __restrict__ term) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;  // 0..T-1 running (x[t+1]); T: terminal (x[T])
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  const float gx = goal[0], gy = goal[1];
  const float* xt = x + static_cast<long long>(t == b.horizon ? b.horizon : t + 1) * kNx * s + k;
  const float q = cost(xt[0], xt[s], xt[2 * s], xt[3 * s], gx, gy, wv);
  if (t < b.horizon) out[t * s + k] += weight * static_cast<double>(q);
  else term[k] += weight * static_cast<double>(terminal * q);
}

class SpikeCostCuda final : public mppi::CostCuda {
 public:
  SpikeCostCuda(const mppi::Cost* cpu, float wv, float terminal) : cpu_(cpu), wv_(wv), terminal_(terminal) {}
  std::size_t refresh_bytes() const override { return 2 * sizeof(float); }
  void bind_refresh(void* host, const void* device) override {
    goal_h_ = static_cast<float*>(host);
    goal_d_ = static_cast<const float*>(device);
  }
  bool prepare(const mppi::DeviceBatch&, std::string* error) override {
    if (!goal_h_ || !goal_d_) {
      *error = "spike cost: no refresh slice bound for the goal";
      return false;
    }
    before_replay(nullptr);
    return true;
  }
  void before_replay(mppi::CudaStream) override {
    goal_h_[0] = static_cast<float>(cpu_->reference().goal.position[0]);
    goal_h_[1] = static_cast<float>(cpu_->reference().goal.position[1]);
  }
  void enqueue_cost(const mppi::DeviceBatch& b, const float* x, const float* v, double weight,
                    double* out, double* terminal, mppi::CudaStream stream) override {
    (void)v;
    const int threads = 128;
    dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    cost_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, goal_d_, x, weight, wv_, terminal_, out,
                                                                         terminal);
  }

 private:
  const mppi::Cost* cpu_;
  float wv_, terminal_;
  float* goal_h_ = nullptr;        // refresh slice: host
  const float* goal_d_ = nullptr;  // and device
};

}  // namespace

mppi::CostCuda* make_cost_cuda(const mppi::Cost* cpu, float wv, float terminal) {
  return new SpikeCostCuda(cpu, wv, terminal);
}

}  // namespace mppi_spike
