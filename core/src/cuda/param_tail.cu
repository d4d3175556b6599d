// param_tail.cu - the tail and anchor of Optimizer::shift() with a
// parameterisation (param_path.hpp), the rules of NominalSequence::init_tail().
#include <cuda_runtime.h>

#include "cuda/param_path.hpp"
#include "mppi/settings.hpp"

namespace mppi::cuda_backend {
namespace {

__global__ void param_tail_kernel(int T, int nu, int tail_rule, const float* __restrict__ nominal,
                                  const float* __restrict__ u, const float* __restrict__ executed,
                                  float* __restrict__ tail, float* __restrict__ anchor) {
  for (int j = threadIdx.x; j < nu; j += blockDim.x) {
    const float last = u[(T - 1) * nu + j];
    tail[j] = tail_rule == static_cast<int>(TailInit::kZero)      ? 0.f
              : tail_rule == static_cast<int>(TailInit::kNominal) ? nominal[j]
                                                                  : last;
    anchor[j] = executed[j];
  }
}

}  // namespace

void launch_param_tail(cudaStream_t s, int T, int nu, int tail_rule, const float* nominal, const float* u,
                       const float* executed, float* tail, float* anchor) {
  param_tail_kernel<<<1, 32, 0, s>>>(T, nu, tail_rule, nominal, u, executed, tail, anchor);
}

}  // namespace mppi::cuda_backend
