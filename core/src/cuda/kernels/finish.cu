// kernels/finish.cu - the end of a replay: the output block (diagnostics and
// the nominal sequence, written to mapped pinned memory where possible) and
// the gather of the recorded rollouts.
#include <cuda_runtime.h>

#include "cuda/kernels/launch.hpp"

namespace mppi::cuda_backend {
namespace {

// After smoothing: if no update of this replay was accepted, the sequence is
// the one before smoothing (the CPU skips the smoother then). Pack the output.
// With host_out (mapped pinned memory), also write the whole output block
// (diagnostics, then u) there: no copy node after this kernel.
__global__ void finish_kernel(int T, int nu, const float* __restrict__ keep, float* __restrict__ u,
                              const DeviceDiag* __restrict__ diag, float* __restrict__ out_u,
                              char* __restrict__ host_out) {
  const bool restore = diag->any_update == 0;
  float* host_u = host_out ? reinterpret_cast<float*>(host_out + kDiagBytes) : nullptr;
  for (int i = blockIdx.x * blockDim.x + threadIdx.x; i < T * nu; i += gridDim.x * blockDim.x) {
    const float val = restore ? keep[i] : u[i];
    u[i] = val;
    out_u[i] = val;
    if (host_u) host_u[i] = val;
  }
  if (host_out && blockIdx.x == 0 && threadIdx.x < static_cast<int>(kDiagBytes / sizeof(int)))
    reinterpret_cast<int*>(host_out)[threadIdx.x] = reinterpret_cast<const int*>(diag)[threadIdx.x];
}

// Recorded rollouts (visualize_rollouts): out[(r (T+1) + t) nx + i] = x(t, i, idx[r]).
__global__ void gather_rollouts_kernel(int n, int steps, int nx, int S, const int* __restrict__ idx,
                                       const float* __restrict__ x, float* __restrict__ out) {
  const long long per = static_cast<long long>(steps) * nx;
  const long long total = per * n;
  for (long long e = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; e < total;
       e += static_cast<long long>(gridDim.x) * blockDim.x) {
    const int r = static_cast<int>(e / per);
    const long long ti = e - r * per;  // t * nx + i
    out[e] = x[ti * S + idx[r]];
  }
}

}  // namespace

void launch_finish(int grid, int block, cudaStream_t s, int T, int nu, const float* keep, float* u,
                   const DeviceDiag* diag, float* out_u, char* host_out) {
  finish_kernel<<<grid, block, 0, s>>>(T, nu, keep, u, diag, out_u, host_out);
}

void launch_gather_rollouts(int grid, int block, cudaStream_t s, int n, int steps, int nx, int S, const int* idx,
                            const float* x, float* out) {
  gather_rollouts_kernel<<<grid, block, 0, s>>>(n, steps, nx, S, idx, x, out);
}

}  // namespace mppi::cuda_backend
