// GPU half of quadratic_goal: one thread per (step, rollout); the goal's
// reference-tracking entries are read from the core's IterationBlock at
// replay time, the rest are frozen at capture. Same float operations as the
// CPU path (no FMA contraction).
#include <cuda_runtime.h>

#include <memory>

#include "quadratic_goal.hpp"

namespace mppi::plugins {

namespace {

struct GoalParams {
  float q[kMaxStateDim];
  float g[kMaxStateDim];
  int nx;
  int reference_dims;
  float terminal_weight;
};

__global__ void quadratic_goal_kernel(DeviceBatch b, GoalParams p, const float* __restrict__ x, double weight,
                                      double* __restrict__ out, double* __restrict__ term) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;  // 0..T-1: running cost of x[t+1]; T: terminal cost of x[T]
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  const bool terminal = t == b.horizon;
  if (terminal && p.terminal_weight == 0.f) return;
  const float* xt = x + static_cast<long long>(terminal ? b.horizon : t + 1) * b.nx * s + k;
  float o = 0.f;
  for (int i = 0; i < p.nx; ++i) {
    const float q = terminal ? __fmul_rn(p.q[i], p.terminal_weight) : p.q[i];
    if (!terminal && q == 0.f) continue;
    const float g = i < p.reference_dims ? b.iter->reference.position[i] : p.g[i];
    const float d = __fsub_rn(xt[i * s], g);
    o = __fadd_rn(o, __fmul_rn(__fmul_rn(q, d), d));
  }
  if (terminal) term[k] += weight * static_cast<double>(o);
  else out[static_cast<long long>(t) * s + k] += weight * static_cast<double>(o);
}

}  // namespace

class QuadraticGoalCuda final : public CostCuda {
 public:
  explicit QuadraticGoalCuda(const QuadraticGoalCost* c) : c_(c) {}
  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out,
                    double* terminal, CudaStream stream) override {
    (void)v;
    GoalParams p{};
    p.nx = c_->nx_;
    p.reference_dims = c_->reference_dims_ < 3 ? c_->reference_dims_ : 3;
    p.terminal_weight = static_cast<float>(c_->terminal_weight_);
    for (int i = 0; i < p.nx && i < kMaxStateDim; ++i) {
      p.q[i] = c_->qf_[i];
      p.g[i] = c_->gf_[i];
    }
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    quadratic_goal_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, p, x, weight, out, terminal);
  }

 private:
  const QuadraticGoalCost* c_;
};

CostCuda* QuadraticGoalCost::cuda() {
  if (!cuda_) cuda_ = std::make_unique<QuadraticGoalCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
