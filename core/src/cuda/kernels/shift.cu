// kernels/shift.cu - Optimizer::shift() on the device: the executed control
// into the history, the sequence moved by one step, the tail re-initialised
// (the rules of NominalSequence::shift()).
#include <cuda_runtime.h>

#include "cuda/kernels/launch.hpp"
#include "mppi/settings.hpp"

namespace mppi::cuda_backend {
namespace {

// shift(): push the executed u_0 into the history, shift u, re-initialise the tail.
__global__ void shift_kernel(int T, int nu, int H, int tail, const float* __restrict__ nominal,
                             const float* __restrict__ executed, float* __restrict__ u,
                             float* __restrict__ hist, int* __restrict__ hist_len) {
  // single block; in-place shifts done through registers with barriers.
  const int n = T * nu;
  if (H > 0) {
    const int len = *hist_len;
    __syncthreads();
    if (len < H) {
      for (int j = threadIdx.x; j < nu; j += blockDim.x) hist[len * nu + j] = executed[j];
    } else {
      for (int base = 0; base < (H - 1) * nu; base += blockDim.x) {
        const int i = base + threadIdx.x;
        const float val = i < (H - 1) * nu ? hist[i + nu] : 0.f;
        __syncthreads();
        if (i < (H - 1) * nu) hist[i] = val;
        __syncthreads();
      }
      for (int j = threadIdx.x; j < nu; j += blockDim.x) hist[(H - 1) * nu + j] = executed[j];
    }
    __syncthreads();
    if (threadIdx.x == 0 && len < H) *hist_len = len + 1;
  }
  for (int base = 0; base < n - nu; base += blockDim.x) {
    const int i = base + threadIdx.x;
    const float val = i < n - nu ? u[i + nu] : 0.f;
    __syncthreads();
    if (i < n - nu) u[i] = val;
    __syncthreads();
  }
  for (int j = threadIdx.x; j < nu; j += blockDim.x) {
    float* last = u + (T - 1) * nu;
    if (tail == static_cast<int>(TailInit::kZero)) last[j] = 0.f;
    else if (tail == static_cast<int>(TailInit::kNominal)) last[j] = nominal[j];
  }
}

}  // namespace

void launch_shift(int block, cudaStream_t s, int T, int nu, int H, int tail, const float* nominal,
                  const float* executed, float* u, float* hist, int* hist_len) {
  shift_kernel<<<1, block, 0, s>>>(T, nu, H, tail, nominal, executed, u, hist, hist_len);
}

}  // namespace mppi::cuda_backend
