// kernels/update.cu - the update u_t += sum_k w_k (v_tk - u_t) / W, K in
// slices added in a fixed order.
#include <cuda_runtime.h>

#include "cuda/kernels/launch.hpp"
#include "cuda/kernels/reduce.cuh"

namespace mppi::cuda_backend {
namespace {

// Blocks (t, c): u_t += sum_k w_k (v_tk - u_t) / W, the sum over k split in
// `chunks` slices of `chunk` rollouts (so that large K spreads over the whole
// card). Block (t, c) writes its slice's sums to upart; the last block of step
// t to finish (an integer counter, not a float atomic) adds the slices in the
// fixed order c = 0, 1, ... and writes u_t, so the result does not depend on
// which block ran last. W and the count of finite S come reduced from the
// weights kernel. Nothing changes when every rollout was rejected. `keep` receives the resulting u
// (restored by finish_kernel if no update of the replay was accepted: the CPU
// smooths only after an accepted update).
// NMAX: the register arrays' size (4 for nu <= 4: a quarter of the registers
// of kMaxControlDim, so several blocks fit on one multiprocessor).
template <int NMAX>
__global__ void update_kernel(int K, int S, int nu, int chunk, const double* __restrict__ w,
                              const float* __restrict__ v, float* __restrict__ u, float* __restrict__ keep,
                              const Reduced* __restrict__ red, double* __restrict__ upart,
                              unsigned int* __restrict__ counters) {
  __shared__ double sh[kMaxUpdateThreads];
  __shared__ bool last;
  const int t = blockIdx.x, c = blockIdx.y, chunks = gridDim.y;
  const int finite = red->finite;
  const double W = red->W;
  float* ut = u + t * nu;
  if (finite == 0) {
    if (c == 0)
      for (int j = threadIdx.x; j < nu; j += blockDim.x) keep[t * nu + j] = ut[j];
    return;
  }
  const double invW = 1.0 / W;
  double acc[NMAX];
  float uj[NMAX];
#pragma unroll
  for (int j = 0; j < NMAX; ++j) { acc[j] = 0.0; uj[j] = j < nu ? ut[j] : 0.f; }
  // Four rollouts per thread and load (float4 of v, two double2 of w: the
  // slice start and the stride are multiples of 4), in a fixed order; the
  // last, partial group one by one.
  const int k_end = min(K, (c + 1) * chunk);
#pragma unroll 2
  for (int g = c * chunk + 4 * threadIdx.x; g < k_end; g += 4 * blockDim.x) {
    if (g + 3 < k_end) {
      const double2 a = *reinterpret_cast<const double2*>(w + g), b2 = *reinterpret_cast<const double2*>(w + g + 2);
      const double w0 = a.x * invW, w1 = a.y * invW, w2 = b2.x * invW, w3 = b2.y * invW;
#pragma unroll
      for (int j = 0; j < NMAX; ++j) {
        if (j >= nu) break;
        const float4 x = *reinterpret_cast<const float4*>(v + (static_cast<long long>(t) * nu + j) * S + g);
        acc[j] += w0 * static_cast<double>(__fsub_rn(x.x, uj[j]));
        acc[j] += w1 * static_cast<double>(__fsub_rn(x.y, uj[j]));
        acc[j] += w2 * static_cast<double>(__fsub_rn(x.z, uj[j]));
        acc[j] += w3 * static_cast<double>(__fsub_rn(x.w, uj[j]));
      }
    } else {
      for (int k = g; k < k_end; ++k) {
        const double wk = w[k] * invW;
#pragma unroll
        for (int j = 0; j < NMAX; ++j)
          if (j < nu)
            acc[j] += wk * static_cast<double>(__fsub_rn(v[(static_cast<long long>(t) * nu + j) * S + k], uj[j]));
      }
    }
  }
#pragma unroll
  for (int j = 0; j < NMAX; ++j) {
    if (j >= nu) break;
    __syncthreads();
    block_reduce_sum(sh, acc[j]);
    if (threadIdx.x == 0) {
      if (chunks == 1) {
        const float nv = static_cast<float>(static_cast<double>(uj[j]) + sh[0]);
        ut[j] = nv;
        keep[t * nu + j] = nv;
      } else {
        upart[(static_cast<long long>(t) * chunks + c) * nu + j] = sh[0];
      }
    }
  }
  if (chunks == 1) return;
  // Publish this slice, then let the last block of step t add all slices.
  __threadfence();
  if (threadIdx.x == 0) last = atomicAdd(&counters[t], 1u) == static_cast<unsigned int>(chunks - 1);
  __syncthreads();
  if (!last) return;
  __threadfence();
  for (int j = threadIdx.x; j < nu; j += blockDim.x) {
    double s = 0.0;
    for (int i = 0; i < chunks; ++i) s += __ldcg(&upart[(static_cast<long long>(t) * chunks + i) * nu + j]);
    const float nv = static_cast<float>(static_cast<double>(ut[j]) + s);  // ut: only this block writes it
    ut[j] = nv;
    keep[t * nu + j] = nv;
  }
  if (threadIdx.x == 0) counters[t] = 0u;  // ready for the next update
}

}  // namespace

void launch_update(int nmax, dim3 grid, int block, cudaStream_t s, int K, int S, int nu, int chunk, const double* w,
                   const float* v, float* u, float* keep, const Reduced* red, double* upart,
                   unsigned int* counters) {
  if (nmax == 4)
    update_kernel<4><<<grid, block, 0, s>>>(K, S, nu, chunk, w, v, u, keep, red, upart, counters);
  else
    update_kernel<kMaxControlDim><<<grid, block, 0, s>>>(K, S, nu, chunk, w, v, u, keep, red, upart, counters);
}

}  // namespace mppi::cuda_backend
