// kernels/perturb.cu - the first kernel of an update: the perturbed controls
// v = u + eps, the zeroing of the cost buffers, the per-step control
// constants and (first update) the copy of the refresh block.
#include <cuda_runtime.h>

#include "cuda/kernels/launch.hpp"

namespace mppi::cuda_backend {
namespace {

// Per-step constants of the control terms: Ru_t (float) and c0_t = 1/2 u_t'R u_t (double).
__device__ void control_constants(int t, int nu, const ControlTerms* __restrict__ ct, const float* __restrict__ u,
                                  float* __restrict__ Ru, double* __restrict__ c0) {
  const float* ut = u + t * nu;
  double c = 0.0;
  for (int i = 0; i < nu; ++i) {
    double r = 0.0;
    for (int j = 0; j < nu; ++j) r = __dadd_rn(r, __dmul_rn(ct->Rd[i * nu + j], static_cast<double>(ut[j])));
    Ru[t * nu + i] = static_cast<float>(r);
    c = __dadd_rn(c, __dmul_rn(0.5 * static_cast<double>(ut[i]), r));
  }
  c0[t] = c;
}

// v = u + eps (eps read from `eps`, or already in v when eps is null);
// rollout 0 unperturbed when asked; padded lanes get u.
// Also zeroes the step and terminal cost buffers the costs add into (saves two memset nodes).
// With the fused sampler (perturb false) and the fused rollout (zero false) only the
// control constants are left (grid 1 x T).
// Block (0, 0) also copies the refresh block from mapped pinned host memory to
// the device (refresh_n 16-byte words; 0: a captured copy did it), which saves
// the copy node at the head of the graph: no kernel before this one reads it.
__global__ void perturb_kernel(int K, int S, int nu, bool nominal_rollout, bool perturb, bool zero,
                               const float* __restrict__ eps, const float* __restrict__ u, float* __restrict__ v,
                               double* __restrict__ cost, double* __restrict__ term,
                               const ControlTerms* __restrict__ ct, float* __restrict__ Ru, double* __restrict__ c0,
                               const uint4* __restrict__ refresh_src, uint4* __restrict__ refresh_dst,
                               int refresh_n) {
  if (blockIdx.x == 0 && blockIdx.y == 0)
    for (int i = threadIdx.x; i < refresh_n; i += blockDim.x) refresh_dst[i] = refresh_src[i];
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k == 0) control_constants(t, nu, ct, u, Ru, c0);  // once per step (saves a kernel node)
  if (k >= S) return;
  if (zero) {
    cost[static_cast<long long>(t) * S + k] = 0.0;
    if (t == 0) term[k] = 0.0;
  }
  if (!perturb) return;
  for (int j = 0; j < nu; ++j) {
    const float uj = u[t * nu + j];
    const long long i = (static_cast<long long>(t) * nu + j) * S + k;
    const float e = eps ? eps[i] : v[i];
    v[i] = (k >= K || (k == 0 && nominal_rollout)) ? uj : __fadd_rn(e, uj);
  }
}

}  // namespace

void launch_perturb(dim3 grid, int block, cudaStream_t s, int K, int S, int nu, bool nominal_rollout, bool perturb,
                    bool zero, const float* eps, const float* u, float* v, double* cost, double* term,
                    const ControlTerms* ct, float* Ru, double* c0, const uint4* refresh_src, uint4* refresh_dst,
                    int refresh_n) {
  perturb_kernel<<<grid, block, 0, s>>>(K, S, nu, nominal_rollout, perturb, zero, eps, u, v, cost, term, ct, Ru, c0,
                                        refresh_src, refresh_dst, refresh_n);
}

}  // namespace mppi::cuda_backend
