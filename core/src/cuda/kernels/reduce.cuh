// kernels/reduce.cuh - fixed-order reductions inside a warp or a block (no
// atomics: the result does not depend on scheduling). Device code, included
// by the kernel translation units only.
#pragma once

#include <cuda_runtime.h>

namespace mppi::cuda_backend {

static __device__ __forceinline__ bool is_finite(double v) { return isfinite(v); }

// Fixed-order sum/min over one warp (lane 0 gets the result).
template <class T, class Op>
__device__ __forceinline__ T warp_reduce(T v, Op op) {
#pragma unroll
  for (int o = 16; o > 0; o >>= 1) v = op(v, __shfl_down_sync(0xffffffffu, v, o));
  return v;
}

template <class T>
__device__ void block_reduce_sum(T* sh, T v) {
  sh[threadIdx.x] = v;
  __syncthreads();
  for (int s = blockDim.x / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = sh[threadIdx.x] + sh[threadIdx.x + s];
    __syncthreads();
  }
}

// The block's sum, returned to every thread (sh free again on return).
template <class T>
__device__ T block_sum(T* sh, T v) {
  block_reduce_sum(sh, v);
  const T r = sh[0];
  __syncthreads();
  return r;
}

static __device__ void block_reduce_min(double* sh, double v) {
  sh[threadIdx.x] = v;
  __syncthreads();
  for (int s = blockDim.x / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = fmin(sh[threadIdx.x], sh[threadIdx.x + s]);
    __syncthreads();
  }
}

}  // namespace mppi::cuda_backend
