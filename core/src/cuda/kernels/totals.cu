// kernels/totals.cu - from the step costs to the weights: the control terms
// (side branch), the totals S_k summed backwards from the terminal cost, the
// weights w_k = exp(-(S_k - S_min)/lambda) with W and the diagnostics (lambda
// fixed or chosen by the adaptive temperature's bisection); for
// small K the staged totals that fold the control terms and the weights in.
#include <cuda_runtime.h>

#include "cuda/kernels/launch.hpp"
#include "cuda/kernels/reduce.cuh"
#include "mppi/cuda_fused.cuh"

namespace mppi::cuda_backend {
namespace {

// ctl(t, k) = c0_t + (a du'R du + Ru_t'du), du = v_tk - u_t: the control
// terms of one step for the clamped v, in the CPU's order and precision (float
// terms, double sum). One thread per (t, k): it runs on a side branch of the
// graph, beside the costs, which do not read it.
__global__ void control_terms_kernel(int K, int S, int nu, FusedControl fc, const float* __restrict__ v,
                                     double* __restrict__ ctl) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= K) return;
  const float* vt = v + static_cast<long long>(t) * nu * S + k;
  ctl[static_cast<long long>(t) * S + k] =
      fused::control_term(fc, t, nu, [&](int j) { return vt[static_cast<long long>(j) * S]; });
}

// S_k = terminal_k + sum over t = T-1 .. 0 of (state cost + control terms), as
// the CPU sums it. The sum is the one chain left per rollout: its loads come
// kChunk steps at a time, the next chunk in flight while the current one is
// added. Grid-stride over k with a grid fixed by K; per-block partial
// min/sum/count of finite S.
// kMode kCostOnly: the step costs hold the control terms already (fused
// rollout); kCtlBuffer: add the control terms from ctl (separate kernels);
// kCtlInline: compute them from the clamped v (fused::control_term) as the
// step's cost is loaded (fused costs: no control-terms kernel). Fewer
// registers per chunk leave room for two blocks per multiprocessor.
enum TotalsMode { kCostOnly = 0, kCtlBuffer = 1, kCtlInline = 2 };
template <int kMode>
__global__ void totals_kernel(int K, int S, int T, int nu, FusedControl fc, const float* __restrict__ v,
                              const double* __restrict__ cost, const double* __restrict__ ctl,
                              const double* __restrict__ term, double* __restrict__ total, Partials part) {
  __shared__ double sh[kThreads];
  __shared__ int shi[kThreads];
  double mn = INFINITY, sm = 0.0;
  int nf = 0;
  constexpr bool kCtl = kMode != kCostOnly;
  constexpr int kChunk = kCtl ? 8 : 16;
  auto ctl_at = [&](int t, int k) {
    if (kMode == kCtlInline) {
      const float* vt = v + static_cast<long long>(t) * nu * S + k;
      return fused::control_term(fc, t, nu, [&](int j) { return vt[static_cast<long long>(j) * S]; });
    }
    return ctl[static_cast<long long>(t) * S + k];
  };
  for (int k = blockIdx.x * blockDim.x + threadIdx.x; k < K; k += gridDim.x * blockDim.x) {
    double acc = term[k];
    double cc[kChunk], qc[kChunk];
#pragma unroll
    for (int c = 0; c < kChunk; ++c) {
      const int t = T - 1 - c;
      cc[c] = t >= 0 ? cost[static_cast<long long>(t) * S + k] : 0.0;
      qc[c] = kCtl && t >= 0 ? ctl_at(t, k) : 0.0;
    }
    for (int t_hi = T - 1; t_hi >= 0; t_hi -= kChunk) {
      double cn[kChunk], qn[kChunk];
#pragma unroll
      for (int c = 0; c < kChunk; ++c) {
        const int t = t_hi - kChunk - c;
        cn[c] = t >= 0 ? cost[static_cast<long long>(t) * S + k] : 0.0;
        qn[c] = kCtl && t >= 0 ? ctl_at(t, k) : 0.0;
      }
#pragma unroll
      for (int c = 0; c < kChunk; ++c)
        if (t_hi - c >= 0) acc = __dadd_rn(acc, kCtl ? __dadd_rn(cc[c], qc[c]) : cc[c]);
#pragma unroll
      for (int c = 0; c < kChunk; ++c) {
        cc[c] = cn[c];
        qc[c] = qn[c];
      }
    }
    total[k] = acc;
    if (is_finite(acc)) {
      ++nf;
      sm += acc;
      mn = fmin(mn, acc);
    }
  }
  block_reduce_min(sh, mn);
  if (threadIdx.x == 0) part.min[blockIdx.x] = sh[0];
  __syncthreads();
  block_reduce_sum(sh, sm);
  if (threadIdx.x == 0) part.sum[blockIdx.x] = sh[0];
  __syncthreads();
  block_reduce_sum(shi, nf);
  if (threadIdx.x == 0) part.finite[blockIdx.x] = shi[0];
}

// w_k = exp(-(S_k - S_min)/lambda) (0 for non-finite S) for k = first,
// first + step, ... < K, written to w; adds their sums and the sums of their
// squares to *ws and *w2 in ascending k. The loads of S_k come kAhead at a
// time from L2 (S may have been written by other blocks of this kernel).
__device__ __forceinline__ void weights_range(int K, int first, int step, double smin, double inv_lambda,
                                              const double* total, double* w, double* ws, double* w2) {
  constexpr int kAhead = 4;
  for (int j0 = first; j0 < K; j0 += kAhead * step) {
    double sv[kAhead];
#pragma unroll
    for (int a = 0; a < kAhead; ++a) {
      const int j = j0 + a * step;
      sv[a] = j < K ? __ldcg(&total[j]) : 0.0;
    }
#pragma unroll
    for (int a = 0; a < kAhead; ++a) {
      const int j = j0 + a * step;
      if (j >= K) break;
      const double e = is_finite(sv[a]) ? exp(-(sv[a] - smin) * inv_lambda) : 0.0;
      w[j] = e;
      *ws += e;
      *w2 += e * e;
    }
  }
}

// temperature: adaptive. The bisection of adaptive_temperature()
// (optimizer.cpp) by one block: each step's sums of e_k and e_k^2 are block
// sums in a fixed order, so every thread takes the same decision. Returns
// lambda (exp of the upper end). `sh` holds blockDim.x doubles.
__device__ double block_temperature(int K, double smin, const double* __restrict__ total, const TemperatureArgs& ta,
                                    double* sh) {
  if (!is_finite(smin)) return exp(ta.log_hi);
  double lo = ta.log_lo, hi = ta.log_hi;
  for (int i = 0; i < ta.steps; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double inv_lambda = exp(-mid);
    double z = 0.0, q = 0.0;
    for (int k = threadIdx.x; k < K; k += blockDim.x) {
      const double sv = __ldcg(&total[k]);
      const double e = is_finite(sv) ? exp(-__dmul_rn(__dsub_rn(sv, smin), inv_lambda)) : 0.0;
      z += e;
      q = __dadd_rn(q, __dmul_rn(e, e));
    }
    const double Z = block_sum(sh, z);
    const double Q = block_sum(sh, q);
    if (__dmul_rn(Z, Z) >= __dmul_rn(ta.goal, Q)) hi = mid; else lo = mid;
  }
  return exp(hi);
}

// temperature: adaptive, separate-kernel path: one block finds S_min from the
// totals' partials and chooses lambda for the weights kernel.
__global__ void temperature_kernel(int K, int nparts, TemperatureArgs ta, const double* __restrict__ total,
                                   Partials part, Reduced* __restrict__ red) {
  __shared__ double sh[kThreads];
  double mn = INFINITY;
  for (int i = threadIdx.x; i < nparts; i += blockDim.x) mn = fmin(mn, part.min[i]);
  block_reduce_min(sh, mn);
  const double smin = sh[0];
  __syncthreads();
  const double lambda = block_temperature(K, smin, total, ta, sh);
  if (threadIdx.x == 0) red->lambda = lambda;
}

// W, the count of finite S and the diagnostics of one update (thread 0 of
// the block that finished the reduction).
__device__ void publish_weights(int K, bool first, double smin, double W, double W2, int finite, double sum,
                                double lambda, Reduced* __restrict__ red, DeviceDiag* __restrict__ diag) {
  const bool ok = finite > 0;
  diag->lambda = lambda;
  red->W = W;
  red->finite = finite;
  diag->ess = ok ? (W * W) / W2 : 0.0;
  diag->min_cost = ok ? smin : 0.0;
  diag->mean_cost = ok ? sum / finite : 0.0;
  diag->rejected = K - finite;
  diag->all_rejected = ok ? 0 : 1;
  diag->any_update = first ? (ok ? 1 : 0) : (diag->any_update | (ok ? 1 : 0));
  diag->rejected_sum = (first ? 0 : diag->rejected_sum) + (K - finite);
}


// Small K (<= kStagedMaxK): the totals of kTile rollouts per block. All
// threads load the block's T x kTile step costs at once and, with kCtl, add
// the control terms of the clamped v (fused::control_term, as the control
// terms kernel: no such kernel then) into shared memory (independent loads,
// one wait); then kTile threads add them over t = T-1 .. 0 from the terminal
// cost, as totals_kernel and the CPU do. The last block to finish (an integer counter) computes the weights
// w_k = exp(-(S_k - S_min)/lambda) and their sums in a fixed order and
// publishes W and the diagnostics: no separate weights kernel (one graph node
// fewer). `part` holds one entry per block (min, sum, finite).
// kCtl false: the step costs hold the control terms already (fused rollout).
template <bool kCtl>
__global__ void __launch_bounds__(kStagedThreads) totals_staged_kernel(int K, int S, int T, int nu, FusedControl fc,
                                                                       const float* __restrict__ v,
                                                                       const double* __restrict__ cost,
                                                                       const double* __restrict__ term,
                                                                       double* __restrict__ total, Partials part,
                                                                       WeightArgs wa) {
  extern __shared__ double st[];  // T x kTile
  __shared__ double sh[kStagedThreads];
  __shared__ int shi[kStagedThreads];
  __shared__ bool last;
  const int lane = threadIdx.x % kTile, row = threadIdx.x / kTile;
  const int k = blockIdx.x * kTile + lane;
  if (k < K) {
#pragma unroll 2
    for (int t = row; t < T; t += kStagedThreads / kTile) {
      const long long i = static_cast<long long>(t) * S + k;
      double c = cost[i];
      if (kCtl) {
        const float* vt = v + static_cast<long long>(t) * nu * S + k;
        c = __dadd_rn(c, fused::control_term(fc, t, nu, [&](int j) { return vt[static_cast<long long>(j) * S]; }));
      }
      st[t * kTile + lane] = c;
    }
  }
  __syncthreads();
  if (threadIdx.x < 32) {
    double mn = INFINITY, sm = 0.0;
    int nf = 0;
    if (threadIdx.x < kTile && k < K) {
      double acc = term[k];
#pragma unroll 8
      for (int t = T - 1; t >= 0; --t) acc = __dadd_rn(acc, st[t * kTile + lane]);
      total[k] = acc;
      if (is_finite(acc)) {
        nf = 1;
        sm = acc;
        mn = acc;
      }
    }
    mn = warp_reduce(mn, [](double a, double b) { return fmin(a, b); });
    sm = warp_reduce(sm, [](double a, double b) { return a + b; });
    nf = warp_reduce(nf, [](int a, int b) { return a + b; });
    if (threadIdx.x == 0) {
      part.min[blockIdx.x] = mn;
      part.sum[blockIdx.x] = sm;
      part.finite[blockIdx.x] = nf;
      __threadfence();
      last = atomicAdd(wa.counter, 1u) == gridDim.x - 1;
    }
  }
  __syncthreads();
  if (!last) return;
  __threadfence();
  const int nparts = gridDim.x;
  double mn = INFINITY, sm = 0.0;
  int nf = 0;
  for (int i = threadIdx.x; i < nparts; i += blockDim.x) {
    mn = fmin(mn, __ldcg(&part.min[i]));
    sm += __ldcg(&part.sum[i]);
    nf += __ldcg(&part.finite[i]);
  }
  block_reduce_min(sh, mn);
  const double smin = sh[0];
  __syncthreads();
  const int finite = block_sum(shi, nf);
  const double sum = block_sum(sh, sm);
  const double lambda = wa.temp.adaptive ? block_temperature(K, smin, total, wa.temp, sh) : wa.lambda;
  double ws = 0.0, w2 = 0.0;
  weights_range(K, threadIdx.x, blockDim.x, smin, 1.0 / lambda, total, wa.w, &ws, &w2);
  const double W = block_sum(sh, ws);
  const double W2 = block_sum(sh, w2);
  if (threadIdx.x == 0) {
    publish_weights(K, wa.first, smin, W, W2, finite, sum, lambda, wa.red, wa.diag);
    *wa.counter = 0u;  // ready for the next update
  }
}

// Every block reduces the partials of totals_kernel (same fixed order in each
// block), then writes w_k = exp(-(S_k - S_min)/lambda) (0 for non-finite S)
// and its own partial sums of w and w^2.
// The last block to finish (an integer counter) reduces every block's
// partials once, in a fixed order, into `red` (the update's W and count of
// finite S) and writes the diagnostics, so the update's blocks need not.
__global__ void weights_kernel(int K, int nparts, double lambda_fixed, bool adaptive, bool first,
                               const double* __restrict__ total, double* __restrict__ w, Partials part,
                               Reduced* __restrict__ red, unsigned int* __restrict__ counter,
                               DeviceDiag* __restrict__ diag) {
  __shared__ double sh[kThreads];
  __shared__ int shi[kThreads];
  __shared__ bool last;
  const double lambda = adaptive ? red->lambda : lambda_fixed;  // red->W etc. are written later, by the last block
  const double inv_lambda = 1.0 / lambda;
  double mn = INFINITY;
  for (int i = threadIdx.x; i < nparts; i += blockDim.x) mn = fmin(mn, part.min[i]);
  block_reduce_min(sh, mn);
  const double smin = sh[0];
  __syncthreads();
  double ws = 0.0, w2 = 0.0;
  weights_range(K, blockIdx.x * blockDim.x + threadIdx.x, gridDim.x * blockDim.x, smin, inv_lambda, total, w, &ws,
                &w2);
  block_reduce_sum(sh, ws);
  if (threadIdx.x == 0) part.wsum[blockIdx.x] = sh[0];
  __syncthreads();
  block_reduce_sum(sh, w2);
  if (threadIdx.x == 0) part.w2sum[blockIdx.x] = sh[0];
  __threadfence();
  __syncthreads();
  if (threadIdx.x == 0) last = atomicAdd(counter, 1u) == gridDim.x - 1;
  __syncthreads();
  if (!last) return;
  __threadfence();
  double W = 0.0, W2 = 0.0, sm = 0.0;
  int nf = 0;
  for (int i = threadIdx.x; i < nparts; i += blockDim.x) {
    W += __ldcg(&part.wsum[i]);
    W2 += __ldcg(&part.w2sum[i]);
    nf += part.finite[i];
    sm += part.sum[i];
  }
  __syncthreads();
  const int finite = block_sum(shi, nf);
  const double Wt = block_sum(sh, W);
  const double W2t = block_sum(sh, W2);
  const double mean_sum = block_sum(sh, sm);
  if (threadIdx.x == 0) {
    publish_weights(K, first, smin, Wt, W2t, finite, mean_sum, lambda, red, diag);
    *counter = 0u;  // ready for the next update
  }
}

}  // namespace

void launch_control_terms(dim3 grid, int block, cudaStream_t s, int K, int S, int nu, const FusedControl& fc,
                          const float* v, double* ctl) {
  control_terms_kernel<<<grid, block, 0, s>>>(K, S, nu, fc, v, ctl);
}

void launch_totals(bool with_control_terms, int grid, int block, cudaStream_t s, int K, int S, int T,
                   const double* cost, const double* ctl, const double* term, double* total, const Partials& part) {
  const FusedControl none{};
  if (with_control_terms)
    totals_kernel<kCtlBuffer><<<grid, block, 0, s>>>(K, S, T, 0, none, nullptr, cost, ctl, term, total, part);
  else
    totals_kernel<kCostOnly><<<grid, block, 0, s>>>(K, S, T, 0, none, nullptr, cost, ctl, term, total, part);
}

void launch_totals_inline_control(int grid, int block, cudaStream_t s, int K, int S, int T, int nu,
                                  const FusedControl& fc, const float* v, const double* cost, const double* term,
                                  double* total, const Partials& part) {
  totals_kernel<kCtlInline><<<grid, block, 0, s>>>(K, S, T, nu, fc, v, cost, nullptr, term, total, part);
}

void launch_totals_staged(bool with_control_terms, int grid, int block, std::size_t shmem, cudaStream_t s, int K,
                          int S, int T, int nu, const FusedControl& fc, const float* v, const double* cost,
                          const double* term, double* total, const Partials& part, const WeightArgs& wa) {
  if (with_control_terms)
    totals_staged_kernel<true><<<grid, block, shmem, s>>>(K, S, T, nu, fc, v, cost, term, total, part, wa);
  else
    totals_staged_kernel<false><<<grid, block, shmem, s>>>(K, S, T, nu, fc, v, cost, term, total, part, wa);
}

cudaError_t allow_staged_totals_shared_memory(std::size_t shmem) {
  for (auto* kern : {totals_staged_kernel<false>, totals_staged_kernel<true>}) {
    const cudaError_t e =
        cudaFuncSetAttribute(kern, cudaFuncAttributeMaxDynamicSharedMemorySize, static_cast<int>(shmem));
    if (e != cudaSuccess) return e;
  }
  return cudaSuccess;
}

void launch_temperature(int block, cudaStream_t s, int K, int nparts, const TemperatureArgs& ta,
                        const double* total, const Partials& part, Reduced* red) {
  temperature_kernel<<<1, block, 0, s>>>(K, nparts, ta, total, part, red);
}

void launch_weights(int grid, int block, cudaStream_t s, int K, int nparts, double lambda, bool adaptive,
                    bool first, const double* total, double* w, const Partials& part, Reduced* red,
                    unsigned int* counter, DeviceDiag* diag) {
  weights_kernel<<<grid, block, 0, s>>>(K, nparts, lambda, adaptive, first, total, w, part, red, counter, diag);
}

}  // namespace mppi::cuda_backend
