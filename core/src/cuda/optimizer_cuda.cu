// optimizer_cuda.cu - the CUDA backend of the MPPI update.
//
// One iteration is a fixed set of kernels on one stream, captured once into a
// CUDA graph at creation and replayed by iterate():
//   for each of controller.iterations updates:
//     sampler->enqueue_sample         eps (T x nu x Kp); with a counter-based sampler the
//                                      first update's noise was drawn by the previous replay
//     perturb                          v = u + eps (rollout 0: u); zeroes the costs, control
//                                      constants; the first copies the refresh block (IterationBlocks,
//                                      plugin values) from mapped pinned memory
//     dynamics->enqueue_clamp          project v
//     dynamics->enqueue_rollout        x (T+1 x nx x Kp)
//     | side branch: control_terms     c0_t + a du'R du + Ru_t'du per (t, k), beside (K > 8192):
//     costs[c]->enqueue_cost           per-step state costs (double, no atomics)
//   (controller.cuda_fusion: the sampler writes v itself, and one dynamics
//   kernel clamps, rolls out, costs and adds the control terms)
//     totals                           S_k = terminal + sum_t (cost + control terms), backwards;
//                                      K <= 8192: staged in shared memory with the control
//                                      terms, and its last block computes the weights (no
//                                      control terms or weights kernel)
//     weights                          exp(-(S_k - S_min)/lambda), block partial sums
//     update                           u_t += sum_k w_k (v_tk - u_t) / sum_k w_k, K in slices
//                                      of 8192 added in a fixed order by the last block of t
//   gather_rollouts                  visualize_rollouts > 0: the recorded lanes of x
//                                    (copied to pinned memory only by rollout_states())
//   | side branch: the sampler draws the next replay's first noise (counter-based samplers)
//   smoother->enqueue_smooth, dynamics->enqueue_clamp on u (1 lane)
//   finish                           restore u if every rollout was rejected, write the
//                                    output block to mapped pinned memory: the only host round trip
// (Where the device cannot map pinned memory, captured copies move the
// refresh and output blocks instead.)
// The arithmetic mirrors optimizer_cpu.cpp operation by operation (control
// terms in float without FMA contraction, costs and sums in double, the sum
// over t backwards from the terminal cost); reductions over rollouts are
// fixed-order trees (no atomics), so results do not depend on scheduling and
// agree with the CPU backend to rounding.
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "mppi/optimizer.hpp"
#include "mppi/voxel_grid.hpp"
#include "mppi/cuda_fused.cuh"
#include "optimizer_internal.hpp"

namespace mppi {
namespace {

constexpr int kThreads = 256;      // block size of the core's kernels
constexpr int kMaxRedBlocks = 264;  // grid of the reductions over K (2 x 132 SMs), fixed by K only
constexpr int kUpdateChunk = 8192;  // rollouts per block of the update (K / kUpdateChunk slices per step)
constexpr int kTile = 16;           // rollouts per block of the staged totals
constexpr int kStagedThreads = 512; // their block size
constexpr int kMaxUpdateThreads = 512;
constexpr int kStagedMaxK = 8192;   // up to this K: staged totals, the weights in their last block
constexpr std::size_t kStagedMaxShared = 200 * 1024;  // their T x kTile doubles (opt-in above 48 KB)

using Clock = std::chrono::steady_clock;

/// Diagnostics written by the device (head of the output block).
struct DeviceDiag {
  double ess;
  double min_cost;
  double mean_cost;
  std::int32_t rejected;      // last update
  std::int32_t all_rejected;  // last update
  std::int32_t any_update;    // any update of this replay accepted
  std::int32_t rejected_sum;  // over the updates of this replay
  std::int32_t error;         // reserved
  std::int32_t pad;
};
constexpr std::size_t kDiagBytes = 64;
static_assert(sizeof(DeviceDiag) <= kDiagBytes, "diag block");

/// W and the count of finite S, reduced once by the weights kernel's last block.
struct Reduced {
  double W;
  int finite;
  int pad;
};

/// Partial results of the reductions over rollouts, one entry per block.
struct Partials {
  double* min;        // finite min of S
  double* sum;        // finite sum of S
  int* finite;        // count of finite S
  double* wsum;       // sum of unnormalised weights
  double* w2sum;      // sum of their squares
};

using ControlTerms = DeviceControlTerms;  // R = lambda Sigma^-1 (float as the CPU's Rf_, and double)

__device__ __forceinline__ bool is_finite(double v) { return isfinite(v); }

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

__device__ void block_reduce_min(double* sh, double v) {
  sh[threadIdx.x] = v;
  __syncthreads();
  for (int s = blockDim.x / 2; s > 0; s >>= 1) {
    if (threadIdx.x < s) sh[threadIdx.x] = fmin(sh[threadIdx.x], sh[threadIdx.x + s]);
    __syncthreads();
  }
}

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
// kCtl: add the control terms from ctl (separate kernels); without, the step
// costs hold them already (fused rollout). Fewer registers per chunk leave
// room for two blocks per multiprocessor.
template <bool kCtl>
__global__ void totals_kernel(int K, int S, int T, const double* __restrict__ cost, const double* __restrict__ ctl,
                              const double* __restrict__ term, double* __restrict__ total, Partials part) {
  __shared__ double sh[kThreads];
  __shared__ int shi[kThreads];
  double mn = INFINITY, sm = 0.0;
  int nf = 0;
  constexpr int kChunk = kCtl ? 8 : 16;
  for (int k = blockIdx.x * blockDim.x + threadIdx.x; k < K; k += gridDim.x * blockDim.x) {
    double acc = term[k];
    double cc[kChunk], qc[kChunk];
#pragma unroll
    for (int c = 0; c < kChunk; ++c) {
      const int t = T - 1 - c;
      cc[c] = t >= 0 ? cost[static_cast<long long>(t) * S + k] : 0.0;
      qc[c] = kCtl && t >= 0 ? ctl[static_cast<long long>(t) * S + k] : 0.0;
    }
    for (int t_hi = T - 1; t_hi >= 0; t_hi -= kChunk) {
      double cn[kChunk], qn[kChunk];
#pragma unroll
      for (int c = 0; c < kChunk; ++c) {
        const int t = t_hi - kChunk - c;
        cn[c] = t >= 0 ? cost[static_cast<long long>(t) * S + k] : 0.0;
        qn[c] = kCtl && t >= 0 ? ctl[static_cast<long long>(t) * S + k] : 0.0;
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

// W, the count of finite S and the diagnostics of one update (thread 0 of
// the block that finished the reduction).
__device__ void publish_weights(int K, bool first, double smin, double W, double W2, int finite, double sum,
                                Reduced* __restrict__ red, DeviceDiag* __restrict__ diag) {
  const bool ok = finite > 0;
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

struct WeightArgs {
  double inv_lambda;
  bool first;
  double* w;
  Reduced* red;
  unsigned int* counter;
  DeviceDiag* diag;
};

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
  double ws = 0.0, w2 = 0.0;
  weights_range(K, threadIdx.x, blockDim.x, smin, wa.inv_lambda, total, wa.w, &ws, &w2);
  const double W = block_sum(sh, ws);
  const double W2 = block_sum(sh, w2);
  if (threadIdx.x == 0) {
    publish_weights(K, wa.first, smin, W, W2, finite, sum, wa.red, wa.diag);
    *wa.counter = 0u;  // ready for the next update
  }
}

// Every block reduces the partials of totals_kernel (same fixed order in each
// block), then writes w_k = exp(-(S_k - S_min)/lambda) (0 for non-finite S)
// and its own partial sums of w and w^2.
// The last block to finish (an integer counter) reduces every block's
// partials once, in a fixed order, into `red` (the update's W and count of
// finite S) and writes the diagnostics, so the update's blocks need not.
__global__ void weights_kernel(int K, int nparts, double inv_lambda, bool first, const double* __restrict__ total,
                               double* __restrict__ w, Partials part, Reduced* __restrict__ red,
                               unsigned int* __restrict__ counter, DeviceDiag* __restrict__ diag) {
  __shared__ double sh[kThreads];
  __shared__ int shi[kThreads];
  __shared__ bool last;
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
    publish_weights(K, first, smin, Wt, W2t, finite, mean_sum, red, diag);
    *counter = 0u;  // ready for the next update
  }
}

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

std::string cuda_msg(cudaError_t e) { return fmt::format("{} ({})", cudaGetErrorString(e), cudaGetErrorName(e)); }

class CudaOptimizer final : public Optimizer {
 public:
  CudaOptimizer(const PipelinePlugins& p, const ProblemSetup& ps, Logger* logger)
      : p_(p), ps_(ps), logger_(logger) {}

  ~CudaOptimizer() override {
    // Graphs first (they hold kernels of plugin libraries), then memory; the
    // plugins (and their libraries) are released after this body.
    if (exec_) cudaGraphExecDestroy(exec_);
    if (graph_) cudaGraphDestroy(graph_);
    for (cudaEvent_t e : events_) cudaEventDestroy(e);
    if (ev_fork_) cudaEventDestroy(ev_fork_);
    if (ev_join_) cudaEventDestroy(ev_join_);
    if (ev_pfork_) cudaEventDestroy(ev_pfork_);
    if (ev_pjoin_) cudaEventDestroy(ev_pjoin_);
    if (stream_) cudaStreamSynchronize(stream_);
    if (side_) cudaStreamSynchronize(side_);
    if (side2_) cudaStreamSynchronize(side2_);
    for (void* d : device_) cudaFree(d);
    for (void* h : pinned_) cudaFreeHost(h);
    if (side2_) cudaStreamDestroy(side2_);
    if (side_) cudaStreamDestroy(side_);
    if (stream_) cudaStreamDestroy(stream_);
  }

  /// Allocates, prepares the plugins, validates one ungraphed pass, captures the graph.
  bool init(std::string* error) {
    const int K = ps_.K, T = ps_.T, nx = ps_.nx, nu = ps_.nu, I = ps_.iterations;
    S_ = ps_.Kp;
    sizes_ = fmt::format("K={} (stride {}), T={}, nx={}, nu={}", K, S_, T, nx, nu);
    if (ps_.cost_to_go) {
      *error = "backend 'cuda': controller.weighting 'cost_to_go' is not implemented on the GPU; use "
               "weighting: total_cost or backend: cpu";
      return false;
    }
    int ndev = 0;
    cudaError_t e = cudaGetDeviceCount(&ndev);
    cudaGetLastError();  // start from a clean (non-sticky) error state
    if (e != cudaSuccess || ndev == 0) {
      *error = fmt::format("backend 'cuda': no CUDA device: {}",
                           e != cudaSuccess ? cuda_msg(e) : std::string("no device found"));
      return false;
    }
    // The chain and the control terms at the greatest priority, the noise
    // drawn ahead at the least (its blocks must not delay the chain's).
    int least = 0, greatest = 0;
    cudaDeviceGetStreamPriorityRange(&least, &greatest);
    if (!check(cudaStreamCreateWithPriority(&stream_, cudaStreamNonBlocking, greatest), "creating the stream", error) ||
        !check(cudaStreamCreateWithPriority(&side_, cudaStreamNonBlocking, greatest), "creating the side stream",
               error) ||
        !check(cudaStreamCreateWithPriority(&side2_, cudaStreamNonBlocking, least), "creating the side stream",
               error) ||
        !check(cudaEventCreateWithFlags(&ev_fork_, cudaEventDisableTiming), "creating events", error) ||
        !check(cudaEventCreateWithFlags(&ev_join_, cudaEventDisableTiming), "creating events", error) ||
        !check(cudaEventCreateWithFlags(&ev_pfork_, cudaEventDisableTiming), "creating events", error) ||
        !check(cudaEventCreateWithFlags(&ev_pjoin_, cudaEventDisableTiming), "creating events", error))
      return false;
    nred_ = std::min((K + kThreads - 1) / kThreads, kMaxRedBlocks);
    // Staged totals (weights folded in) for small K when T x kTile doubles fit shared memory.
    staged_shmem_ = sizeof(double) * static_cast<std::size_t>(T) * kTile;
    staged_ = K <= kStagedMaxK && staged_shmem_ <= kStagedMaxShared;
    staged_blocks_ = (K + kTile - 1) / kTile;
    const int nparts = std::max(nred_, staged_ ? staged_blocks_ : 1);
    chunks_ = (K + kUpdateChunk - 1) / kUpdateChunk;
    // 512 threads for one slice of 2048 .. 8192 rollouts: fewer rollouts per
    // thread (measured on the H200: -1 us at K = 2700, +1 us at K = 256); with
    // several slices 256 (at K = 131,072 512 threads made the update 45 us slower:
    // fewer resident warps).
    update_threads_ = K >= 2048 && chunks_ == 1 ? kMaxUpdateThreads : kThreads;
    const std::size_t nv = static_cast<std::size_t>(T) * nu * S_;
    const std::size_t nxs = static_cast<std::size_t>(T + 1) * nx * S_;
    // The device halves, checked before anything is allocated.
    struct Named { CudaPart* part; std::string name; };
    std::vector<Named> parts;
    parts.push_back({p_.dynamics->cuda(), p_.dynamics->instance_name()});
    parts.push_back({p_.sampler->cuda(), p_.sampler->instance_name()});
    if (p_.smoother) parts.push_back({p_.smoother->cuda(), p_.smoother->instance_name()});
    for (auto& c : p_.costs) parts.push_back({c.cost->cuda(), c.cost->instance_name()});
    for (auto& n : parts) {
      if (!n.part) {
        *error = fmt::format("backend 'cuda': plugin instance '{}' has no CUDA implementation", n.name);
        return false;
      }
    }
    // The refresh block: the IterationBlocks, then each part's slice (64-byte
    // aligned), copied to the device by one captured copy per replay.
    auto align = [](std::size_t n) { return (n + 63) / 64 * 64; };
    // I + 1 iteration blocks: the last one is the next replay's first update
    // (its noise may be drawn ahead, see presample_).
    refresh_bytes_ = align(sizeof(IterationBlock) * (I + 1));
    for (auto& n : parts) {
      const std::size_t nb = n.part->refresh_bytes();
      refresh_off_.push_back(nb > 0 ? refresh_bytes_ : std::size_t(-1));
      refresh_bytes_ += align(nb);
    }
    char* d_refresh = nullptr;
    char* h_refresh = nullptr;
    bool ok = alloc(&d_refresh, refresh_bytes_, "the refresh block (iteration blocks, plugin values)", error) &&
              pin(&h_refresh, refresh_bytes_, "the refresh block", error, &refresh_src_);
    if (!ok) return false;
    std::memset(h_refresh, 0, refresh_bytes_);
    d_refresh_ = d_refresh;
    h_refresh_ = h_refresh;
    d_iter_ = reinterpret_cast<IterationBlock*>(d_refresh);
    h_iter_ = reinterpret_cast<IterationBlock*>(h_refresh);
    ok = 
              alloc(&d_v_, nv, "controls v (T x nu x K)", error) &&
              alloc(&d_cost_, static_cast<std::size_t>(T) * S_, "step costs (T x K, double)", error) &&
              alloc(&d_upart_, static_cast<std::size_t>(T) * chunks_ * nu, "update slices", error) &&
              alloc(&d_counters_, static_cast<std::size_t>(T) + 1, "update counters", error) &&
              alloc(&d_red_, 1, "reduced weights", error) &&
              alloc(&d_term_, S_, "terminal costs", error) && alloc(&d_total_, S_, "total costs", error) &&
              alloc(&d_w_, S_, "weights", error) && alloc(&d_u_, static_cast<std::size_t>(T) * nu, "u", error) &&
              alloc(&d_keep_, static_cast<std::size_t>(T) * nu, "u copy", error) &&
              alloc(&d_Ru_, static_cast<std::size_t>(T) * nu, "Ru", error) &&
              alloc(&d_c0_, T, "c0", error) && alloc(&d_ct_, 1, "control terms", error) &&
              alloc(&d_nominal_, nu, "nominal input", error) &&
              alloc(&d_hist_, static_cast<std::size_t>(std::max(ps_.history_length, 1)) * nu, "history", error) &&
              alloc(&d_hist_len_, 1, "history length", error) &&
              alloc(&part_.min, nparts, "partials", error) && alloc(&part_.sum, nparts, "partials", error) &&
              alloc(&part_.finite, nparts, "partials", error) && alloc(&part_.wsum, nparts, "partials", error) &&
              alloc(&part_.w2sum, nparts, "partials", error);
    if (!ok) return false;
    out_bytes_ = kDiagBytes + sizeof(float) * static_cast<std::size_t>(T) * nu;
    char* dout = nullptr;
    char* hout = nullptr;
    if (!alloc(&dout, out_bytes_, "output block", error) ||
        !pin(&hout, out_bytes_, "output block", error, &host_out_dev_))
      return false;
    vis_n_ = static_cast<int>(ps_.vis_index.size());
    if (vis_n_ > 0) {
      const std::size_t nvis = static_cast<std::size_t>(vis_n_) * (T + 1) * nx;
      if (!alloc(&d_vis_idx_, vis_n_, "recorded rollout indices", error) ||
          !alloc(&d_vis_, nvis, "recorded rollouts (visualize_rollouts x (T+1) x nx)", error) ||
          !pin(&h_vis_, nvis, "recorded rollouts", error) ||
          !check(cudaMemcpy(d_vis_idx_, ps_.vis_index.data(), sizeof(int) * vis_n_, cudaMemcpyHostToDevice),
                 "uploading the recorded rollout indices", error))
        return false;
      std::memset(h_vis_, 0, sizeof(float) * nvis);
    }
    d_out_ = dout;
    h_out_ = hout;
    d_diag_ = reinterpret_cast<DeviceDiag*>(dout);
    h_diag_ = reinterpret_cast<const DeviceDiag*>(hout);
    h_u_ = reinterpret_cast<float*>(hout + kDiagBytes);
    d_out_u_ = reinterpret_cast<float*>(dout + kDiagBytes);

    // Map on the device.
    if (p_.map && p_.map->cell_count() > 0) {
      if (!alloc(&d_map_, p_.map->cell_count(), "voxel map", error)) return false;
      map_cells_ = p_.map->cell_count();
      if (!check(cudaMemcpy(d_map_, p_.map->data(), map_cells_, cudaMemcpyHostToDevice), "uploading the map", error))
        return false;
      p_.map->clear_changes();
      map_version_ = p_.map->version();
    }

    // Constants.
    ControlTerms ct{};
    for (int i = 0; i < nu * nu; ++i) {
      ct.R[i] = static_cast<float>(ps_.R[i]);
      ct.Rd[i] = ps_.R[i];
    }
    ct.a = 0.5f * (1.0f - 1.0f / static_cast<float>(ps_.nu_factor));
    ct.diagonal = ps_.r_diagonal ? 1 : 0;
    if (!check(cudaMemcpy(d_ct_, &ct, sizeof ct, cudaMemcpyHostToDevice), "uploading constants", error) ||
        !check(cudaMemcpy(d_nominal_, ps_.nominal_u.data(), sizeof(float) * nu, cudaMemcpyHostToDevice),
               "uploading constants", error) ||
        !check(cudaMemset(d_diag_, 0, sizeof(DeviceDiag)), "clearing diagnostics", error) ||
        !check(cudaMemset(d_counters_, 0, sizeof(unsigned int) * (T + 1)), "clearing the update counters", error))
      return false;

    host_u_.assign(static_cast<std::size_t>(T) * nu, 0.f);
    u0_.assign(nu, 0.f);
    weights_out_.assign(K, 0.0);
    costs_out_.assign(K, 0.0);
    nom_states_.assign(static_cast<std::size_t>(T + 1) * nx, 0.f);
    nom_x_.assign(static_cast<std::size_t>(T + 1) * nx * kBlockLanes, 0.f);
    nom_v_.assign(static_cast<std::size_t>(T) * nu * kBlockLanes, 0.f);
    std::fill(std::begin(x0_), std::end(x0_), 0.f);

    // Batches, one per inner iteration (they differ by the IterationBlock).
    batches_.resize(I);
    for (int it = 0; it < I; ++it) {
      DeviceBatch& b = batches_[it];
      b.rollouts = K;
      b.stride = S_;
      b.horizon = T;
      b.dt = ps_.dt;
      b.nx = nx;
      b.nu = nu;
      b.iter = d_iter_ + it;
      if (d_map_) {
        const GridGeometry& g = p_.map->geometry();
        b.map.cells = d_map_;
        for (int a = 0; a < 3; ++a) {
          b.map.size[a] = g.size[a];
          b.map.origin[a] = static_cast<float>(g.origin[a]);
          b.map.inv_resolution[a] = static_cast<float>(1.0 / g.resolution[a]);
        }
        b.map.outside = static_cast<std::int8_t>(p_.map->outside());
      }
    }
    seq_batch_ = batches_[0];
    seq_batch_.rollouts = 1;
    seq_batch_.stride = 1;
    next_batch_ = batches_[0];
    next_batch_.iter = d_iter_ + I;

    p_.sampler->set_scale(ps_.williams ? ps_.nu_factor : 1.0);
    // Prepare every device half (allocations happen here, outside capture).
    for (std::size_t i = 0; i < parts.size(); ++i) parts[i].part->bind_refresh(refresh_host(i), refresh_device(i));
    for (auto& n : parts) {
      std::string why;
      if (!n.part->prepare(batches_[0], &why)) {
        *error = fmt::format("backend 'cuda': {}: preparing the device half failed ({}): {}", n.name, sizes_, why);
        return false;
      }
      parts_.push_back(n.part);
    }
    // Fused kernels (controller.cuda_fusion): a sampler that writes the
    // perturbed controls itself; a dynamics that evaluates the (single) cost
    // in its rollout, so that the states need not be stored.
    fctl_.terms = d_ct_;
    fctl_.u = d_u_;
    fctl_.Ru = d_Ru_;
    fctl_.c0 = d_c0_;
    if (ps_.cuda_fusion) {
      fused_sample_ = p_.sampler->cuda()->can_sample_perturbed();
      if (p_.costs.size() == 1) {
        fcost_ = p_.costs[0].cost->cuda()->fused();
        fused_rollout_ = fcost_.key != nullptr && p_.dynamics->cuda()->can_fuse(fcost_);
      }
      if (logger_)
        logger_->info(fmt::format(
            "cuda optimizer: fused kernels: perturbed sampling {} ({}), rollout with cost {} ({} + {})",
            fused_sample_ ? "on" : "off", p_.sampler->instance_name(), fused_rollout_ ? "on" : "off",
            p_.dynamics->instance_name(),
            p_.costs.size() == 1 ? p_.costs[0].cost->instance_name() : std::string("several costs")));
    }
    // States: not needed by a fused rollout unless rollouts are recorded; the
    // control terms' buffer only by the separate kernels.
    if ((!fused_rollout_ || vis_n_ > 0) && !alloc(&d_x_, nxs, "states x (T+1 x nx x K)", error)) return false;
    if (!fused_rollout_ && !staged_ &&
        !alloc(&d_ctl_, static_cast<std::size_t>(T) * S_, "control terms (T x K, double)", error))
      return false;
    // Noise drawn ahead: a counter-based sampler's next draws on a side branch
    // of this replay (the separate-kernel path; the fused sampler has no noise
    // buffer). MPPI_CUDA_NO_PRESAMPLE: test/bench switch, draw in the chain.
    presample_ = !fused_sample_ && p_.sampler->cuda()->counter_based() &&
                 std::getenv("MPPI_CUDA_NO_PRESAMPLE") == nullptr;
    if (presample_ && !alloc(&d_eps_, nv, "noise drawn ahead (T x nu x K)", error)) return false;
    // The refresh block read by the first kernel (mapped memory) when no
    // kernel before it reads the block: the sampler comes after it.
    refresh_in_kernel_ = refresh_src_ != nullptr && (presample_ || fused_sample_);
    if (staged_ && staged_shmem_ > 48 * 1024) {
      for (auto* kern : {totals_staged_kernel<false>, totals_staged_kernel<true>})
        if (!check(cudaFuncSetAttribute(kern, cudaFuncAttributeMaxDynamicSharedMemorySize,
                                        static_cast<int>(staged_shmem_)), "sizing the totals' shared memory", error))
          return false;
    }
    stage_events_ = std::getenv("MPPI_CUDA_STAGE_EVENTS") != nullptr;
    // Debug/test switch: enqueue the same work without the graph every iteration.
    ungraphed_ = std::getenv("MPPI_CUDA_NO_GRAPH") != nullptr;
    if (stage_events_) {
      events_.resize(2 + 4 * I);
      for (auto& ev : events_)
        if (!check(cudaEventCreate(&ev), "creating events", error)) return false;
    }
    reset(nullptr);
    // One ungraphed pass with a check after every stage: a kernel error is
    // reported with the stage that raised it.
    for (auto* part : parts_) part->before_replay(stream_);
    if (presample_) prologue_sample();
    if (!enqueue_all(true, error)) return false;
    if (!check(cudaStreamSynchronize(stream_), "first (ungraphed) iteration", error)) return false;
    // Capture.
    if (!check(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeThreadLocal), "beginning the capture", error))
      return false;
    std::string why;
    const bool enq = enqueue_all(false, &why);
    cudaGraph_t g = nullptr;
    const cudaError_t ce = cudaStreamEndCapture(stream_, &g);
    graph_ = g;
    if (!enq) { *error = why; return false; }
    if (!check(ce, "capturing the iteration graph", error)) return false;
    if (!check(cudaGraphInstantiate(&exec_, graph_, 0), "instantiating the iteration graph", error)) return false;
    if (!check(cudaGraphUpload(exec_, stream_), "uploading the graph", error)) return false;
    reset(nullptr);
    diag_ = OptimizerDiagnostics{};
    presample_valid_ = false;  // the first replay draws its own noise first
    return check(cudaStreamSynchronize(stream_), "preparing the first replay", error);
  }

  Backend backend() const override { return Backend::kCuda; }
  int rollouts() const override { return ps_.K; }
  int horizon() const override { return ps_.T; }
  int nx() const override { return ps_.nx; }
  int nu() const override { return ps_.nu; }

  void reset(const float* u_init) override {
    const int T = ps_.T, nu = ps_.nu;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        host_u_[static_cast<std::size_t>(t) * nu + j] =
            u_init ? u_init[static_cast<std::size_t>(t) * nu + j]
                   : (ps_.tail == TailInit::kZero ? 0.f : ps_.nominal_u[j]);
    std::memcpy(h_u_, host_u_.data(), sizeof(float) * T * nu);
    std::memcpy(u0_.data(), host_u_.data(), sizeof(float) * nu);
    const int zero = 0;
    cudaMemcpyAsync(d_u_, host_u_.data(), sizeof(float) * T * nu, cudaMemcpyHostToDevice, stream_);
    cudaMemcpyAsync(d_out_u_, host_u_.data(), sizeof(float) * T * nu, cudaMemcpyHostToDevice, stream_);
    cudaMemcpyAsync(d_hist_len_, &zero, sizeof(int), cudaMemcpyHostToDevice, stream_);
    cudaStreamSynchronize(stream_);
  }

  void set_reference(const Reference& ref) override {
    for (auto& c : p_.costs) c.cost->set_reference(ref);
    DeviceReference& r = ref_;
    for (int a = 0; a < 3; ++a) {
      r.position[a] = static_cast<float>(ref.position[a]);
      r.next_position[a] = static_cast<float>(ref.next_position[a]);
    }
    r.yaw = static_cast<float>(ref.yaw);
    r.max_speed = static_cast<float>(ref.max_speed);
    r.goal_index = ref.goal_index;
    r.landing = ref.landing ? 1 : 0;
  }

  void map_changed() override {}  // iterate() checks the map's change list itself

  const float* iterate(const float* x0) override {
    const auto t0 = Clock::now();
    const int nx = ps_.nx, nu = ps_.nu;
    std::memcpy(x0_, x0, sizeof(float) * nx);
    for (int it = 0; it < ps_.iterations; ++it) {
      IterationBlock& b = h_iter_[it];
      b.iteration = diag_.iteration + static_cast<std::uint64_t>(it);
      b.seed = ps_.seed;
      std::memcpy(b.x0, x0, sizeof(float) * nx);
      b.reference = ref_;
    }
    h_iter_[ps_.iterations] = h_iter_[0];
    h_iter_[ps_.iterations].iteration = diag_.iteration + static_cast<std::uint64_t>(ps_.iterations);
    upload_map_changes();
    for (std::size_t i = 0; i < parts_.size(); ++i) {
      parts_[i]->bind_refresh(refresh_host(i), refresh_device(i));
      parts_[i]->before_replay(stream_);
    }
    // Noise drawn ahead for another counter (first replay, after a failure):
    // draw this update's first.
    if (presample_ && (!presample_valid_ || presampled_for_ != diag_.iteration)) prologue_sample();
    cudaError_t e = cudaSuccess;
    if (ungraphed_) {
      std::string why;
      if (!enqueue_all(false, &why)) e = cudaGetLastError() != cudaSuccess ? cudaErrorLaunchFailure : cudaErrorUnknown;
    } else {
      e = cudaGraphLaunch(exec_, stream_);
    }
    if (e == cudaSuccess) e = cudaStreamSynchronize(stream_);
    if (e != cudaSuccess) {
      // Hold the previous command; report once (error path, not the normal hot path).
      if (!failed_ && logger_)
        logger_->error(fmt::format("cuda optimizer: iteration failed ({}): {}", sizes_, cuda_msg(e)));
      failed_ = true;
      diag_.all_rejected = true;
      presample_valid_ = false;
      return u0_.data();
    }
    const DeviceDiag& d = *h_diag_;
    diag_.effective_sample_size = d.ess;
    diag_.min_cost = d.min_cost;
    diag_.mean_cost = d.mean_cost;
    diag_.rejected = d.rejected;
    diag_.rejected_total += static_cast<std::uint64_t>(d.rejected_sum);
    diag_.all_rejected = d.all_rejected != 0;
    diag_.iteration += static_cast<std::uint64_t>(ps_.iterations);
    presampled_for_ = diag_.iteration;  // the side branch drew the next update's noise
    presample_valid_ = presample_;
    std::memcpy(host_u_.data(), h_u_, sizeof(float) * ps_.T * nu);
    std::memcpy(u0_.data(), h_u_, sizeof(float) * nu);
    if (stage_events_) read_stage_times();
    times_.total = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return u0_.data();
  }

  void shift() override {
    const int T = ps_.T, nu = ps_.nu;
    // device: the executed u_0 is the head of the output block's copy (d_out_u_).
    shift_kernel<<<1, kThreads, 0, stream_>>>(T, nu, ps_.history_length, static_cast<int>(ps_.tail),
                                              d_nominal_, d_out_u_, d_u_, d_hist_, d_hist_len_);
    // Keep d_out_u_'s head equal to the executed control only until the next
    // replay rewrites it; host mirror shifted the same way.
    if (T > 1) std::memmove(host_u_.data(), host_u_.data() + nu, sizeof(float) * (T - 1) * nu);
    float* last = &host_u_[static_cast<std::size_t>(T - 1) * nu];
    if (ps_.tail == TailInit::kZero) for (int j = 0; j < nu; ++j) last[j] = 0.f;
    else if (ps_.tail == TailInit::kNominal) for (int j = 0; j < nu; ++j) last[j] = ps_.nominal_u[j];
  }

  const float* nominal_controls() const override { return host_u_.data(); }

  const float* nominal_states() override {
    // On the host through the plugin's CPU step, 32 identical lanes (the CPU
    // backend's block), lane 0 kept. Not hot path.
    constexpr int L = kBlockLanes;
    const int T = ps_.T, nu = ps_.nu, nx = ps_.nx;
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int l = 0; l < L; ++l)
          nom_v_[(static_cast<std::size_t>(t) * nu + j) * L + l] = host_u_[static_cast<std::size_t>(t) * nu + j];
    for (int i = 0; i < nx; ++i)
      for (int l = 0; l < L; ++l) nom_x_[static_cast<std::size_t>(i) * L + l] = x0_[i];
    for (int t = 0; t < T; ++t) {
      BatchView<const float> xv{nom_x_.data() + static_cast<std::size_t>(t) * nx * L, 1, nx, L, L};
      BatchView<const float> uv{nom_v_.data() + static_cast<std::size_t>(t) * nu * L, 1, nu, L, L};
      BatchView<float> xn{nom_x_.data() + static_cast<std::size_t>(t + 1) * nx * L, 1, nx, L, L};
      p_.dynamics->step(xv, uv, ps_.dt, xn);
    }
    for (int t = 0; t <= T; ++t)
      for (int i = 0; i < nx; ++i)
        nom_states_[static_cast<std::size_t>(t) * nx + i] = nom_x_[(static_cast<std::size_t>(t) * nx + i) * L];
    return nom_states_.data();
  }

  const std::vector<double>& weights() override {
    cudaMemcpy(weights_out_.data(), d_w_, sizeof(double) * ps_.K, cudaMemcpyDeviceToHost);
    double z = 0.0;
    for (double w : weights_out_) z += w;
    if (z > 0)
      for (double& w : weights_out_) w /= z;
    return weights_out_;
  }
  const std::vector<double>& costs() override {
    cudaMemcpy(costs_out_.data(), d_total_, sizeof(double) * ps_.K, cudaMemcpyDeviceToHost);
    return costs_out_;
  }
  const OptimizerDiagnostics& diagnostics() const override { return diag_; }
  const StageTimes& last_times() const override { return times_; }

  // Requested diagnostics: one asynchronous copy of the gathered states into
  // pinned memory, then a wait on the stream (only when asked).
  const float* rollout_states(int* count) override {
    if (count) *count = 0;
    if (vis_n_ == 0) return nullptr;
    const std::size_t bytes = sizeof(float) * static_cast<std::size_t>(vis_n_) * (ps_.T + 1) * ps_.nx;
    cudaError_t e = cudaMemcpyAsync(h_vis_, d_vis_, bytes, cudaMemcpyDeviceToHost, stream_);
    if (e == cudaSuccess) e = cudaStreamSynchronize(stream_);
    if (e != cudaSuccess) {
      cudaGetLastError();
      return nullptr;
    }
    if (count) *count = vis_n_;
    return h_vis_;
  }

 private:
  template <class T>
  bool alloc(T** p, std::size_t n, const char* what, std::string* error) {
    void* d = nullptr;
    const cudaError_t e = cudaMalloc(&d, n * sizeof(T));
    if (e != cudaSuccess) {
      cudaGetLastError();
      std::size_t free_b = 0, total_b = 0;
      cudaMemGetInfo(&free_b, &total_b);
      *error = fmt::format("backend 'cuda': cannot allocate {} ({:.1f} MB) for {}: {}; {:.0f} MB free on the "
                           "device; reduce controller.rollouts or controller.horizon",
                           what, n * sizeof(T) / 1e6, sizes_, cuda_msg(e), free_b / 1e6);
      return false;
    }
    device_.push_back(d);
    *p = static_cast<T*>(d);
    return true;
  }
  // With `dev`: mapped pinned memory and its device pointer (null when the
  // device cannot map host memory; the caller then copies with a graph node).
  template <class T, class D = void>
  bool pin(T** p, std::size_t n, const char* what, std::string* error, D** dev = nullptr) {
    void* h = nullptr;
    if (dev) {
      *dev = nullptr;
      if (cudaHostAlloc(&h, n * sizeof(T), cudaHostAllocMapped) == cudaSuccess) {
        void* d = nullptr;
        if (cudaHostGetDevicePointer(&d, h, 0) == cudaSuccess) *dev = static_cast<D*>(d);
        cudaGetLastError();
        pinned_.push_back(h);
        *p = static_cast<T*>(h);
        return true;
      }
      cudaGetLastError();
    }
    const cudaError_t e = cudaMallocHost(&h, n * sizeof(T));
    if (e != cudaSuccess) {
      cudaGetLastError();
      *error = fmt::format("backend 'cuda': cannot allocate pinned host memory for {} ({}): {}", what, sizes_,
                           cuda_msg(e));
      return false;
    }
    pinned_.push_back(h);
    *p = static_cast<T*>(h);
    return true;
  }
  bool check(cudaError_t e, const char* stage, std::string* error) {
    if (e == cudaSuccess) return true;
    cudaGetLastError();
    *error = fmt::format("backend 'cuda': {} failed ({}): {}", stage, sizes_, cuda_msg(e));
    return false;
  }
  // After each stage of the ungraphed validation pass: launch errors and
  // (with sync) execution errors, named by stage.
  bool stage_ok(bool validate, const std::string& stage, std::string* error) {
    cudaError_t e = cudaPeekAtLastError();
    if (e == cudaSuccess && validate) e = cudaStreamSynchronize(stream_);
    if (e == cudaSuccess) return true;
    cudaGetLastError();
    *error = fmt::format("backend 'cuda': stage '{}' failed ({}): {}", stage, sizes_, cuda_msg(e));
    return false;
  }
  void record(int i) {
    if (!stage_events_) return;
    // Inside a capture a plain cudaEventRecord only expresses a dependency;
    // an event node that records at replay time needs the External flag.
    cudaStreamCaptureStatus cs = cudaStreamCaptureStatusNone;
    cudaStreamIsCapturing(stream_, &cs);
    if (cs == cudaStreamCaptureStatusActive)
      cudaEventRecordWithFlags(events_[i], stream_, cudaEventRecordExternal);
    else
      cudaEventRecord(events_[i], stream_);
  }

  // This update's noise when the side branch of the last replay did not draw
  // it (first replay, after a failure): the refresh block, then the sampler,
  // on the stream before the graph.
  void prologue_sample() {
    cudaMemcpyAsync(d_refresh_, h_refresh_, refresh_bytes_, cudaMemcpyHostToDevice, stream_);
    p_.sampler->cuda()->enqueue_sample(batches_[0], d_eps_, static_cast<void*>(stream_));
  }

  template <bool kCtl>
  void enqueue_totals(int it) {
    const int K = ps_.K, T = ps_.T;
    if (staged_) {
      const WeightArgs wa{1.0 / ps_.lambda, it == 0, d_w_, d_red_, d_counters_ + T, d_diag_};
      totals_staged_kernel<kCtl><<<staged_blocks_, kStagedThreads, staged_shmem_, stream_>>>(
          K, S_, T, ps_.nu, fctl_, d_v_, d_cost_, d_term_, d_total_, part_, wa);
    } else {
      totals_kernel<kCtl><<<nred_, kThreads, 0, stream_>>>(K, S_, T, d_cost_, d_ctl_, d_term_, d_total_, part_);
    }
  }

  bool enqueue_all(bool validate, std::string* error) {
    const int K = ps_.K, T = ps_.T, nu = ps_.nu, I = ps_.iterations;
    cudaStream_t s = stream_;
    void* vs = static_cast<void*>(s);
    record(0);
    // The refresh block: read by the first kernel from mapped pinned memory
    // when no kernel before it reads the block, else one captured copy.
    if (!refresh_in_kernel_) cudaMemcpyAsync(d_refresh_, h_refresh_, refresh_bytes_, cudaMemcpyHostToDevice, s);
    for (auto* part : parts_) part->enqueue_refresh(vs);
    if (!stage_ok(validate, "refresh", error)) return false;
    const dim3 grid_kt((S_ + kThreads - 1) / kThreads, T);
    const int refresh_words = static_cast<int>(refresh_bytes_ / sizeof(uint4));
    for (int it = 0; it < I; ++it) {
      const DeviceBatch& b = batches_[it];
      const bool copy_here = refresh_in_kernel_ && it == 0;
      const uint4* rsrc = copy_here ? static_cast<const uint4*>(refresh_src_) : nullptr;
      uint4* rdst = reinterpret_cast<uint4*>(d_refresh_);
      const int rn = copy_here ? refresh_words : 0;
      if (fused_sample_) {
        // The control constants (and the zeroing) first: they need no noise,
        // and the sampler reads the refresh block this kernel copies.
        if (fused_rollout_)  // only the control constants are left
          perturb_kernel<<<dim3(1, T), 32, 0, s>>>(K, S_, nu, ps_.nominal_rollout, false, false, nullptr, d_u_, d_v_,
                                                   d_cost_, d_term_, d_ct_, d_Ru_, d_c0_, rsrc, rdst, rn);
        else
          perturb_kernel<<<grid_kt, kThreads, 0, s>>>(K, S_, nu, ps_.nominal_rollout, false, true, nullptr, d_u_,
                                                      d_v_, d_cost_, d_term_, d_ct_, d_Ru_, d_c0_, rsrc, rdst, rn);
        if (!stage_ok(validate, "perturb", error)) return false;
        p_.sampler->cuda()->enqueue_sample_perturbed(b, d_u_, ps_.nominal_rollout, d_v_, vs);
        if (!stage_ok(validate, "sample (" + p_.sampler->instance_name() + ")", error)) return false;
      } else {
        // With presample_ the first update's noise was drawn by the previous
        // replay (or prologue_sample()); later updates draw theirs here.
        if (!(presample_ && it == 0)) {
          p_.sampler->cuda()->enqueue_sample(b, presample_ ? d_eps_ : d_v_, vs);
          if (!stage_ok(validate, "sample (" + p_.sampler->instance_name() + ")", error)) return false;
        }
        perturb_kernel<<<grid_kt, kThreads, 0, s>>>(K, S_, nu, ps_.nominal_rollout, true, !fused_rollout_,
                                                    presample_ ? d_eps_ : nullptr, d_u_, d_v_, d_cost_, d_term_,
                                                    d_ct_, d_Ru_, d_c0_, rsrc, rdst, rn);
        if (!stage_ok(validate, "perturb", error)) return false;
      }
      record(1 + 4 * it);
      if (fused_rollout_) {
        // Clamp, rollout, cost and control terms in the dynamics' kernel.
        p_.dynamics->cuda()->enqueue_fused_rollout(b, d_v_, fcost_, p_.costs[0].weight, fctl_, d_cost_, d_term_,
                                                   vis_n_ > 0 ? d_x_ : nullptr, vs);
        if (!stage_ok(validate, "rollout with cost (fused: " + p_.dynamics->instance_name() + " + " +
                                    p_.costs[0].cost->instance_name() + ")", error))
          return false;
        record(2 + 4 * it);
        enqueue_totals<false>(it);
        if (!stage_ok(validate, "totals", error)) return false;
      } else {
        p_.dynamics->cuda()->enqueue_clamp(b, d_v_, vs);
        if (!stage_ok(validate, "clamp (" + p_.dynamics->instance_name() + ")", error)) return false;
        p_.dynamics->cuda()->enqueue_rollout(b, d_v_, d_x_, vs);
        if (!stage_ok(validate, "rollout (" + p_.dynamics->instance_name() + ")", error)) return false;
        record(2 + 4 * it);
        // Side branch: the control terms need only the clamped v; they run
        // beside the costs and join before the totals. (Beside the rollout
        // they delayed it: their many blocks took the multiprocessors first.)
        // (Staged totals add the control terms themselves.)
        if (!staged_) {
          cudaEventRecord(ev_fork_, s);
          cudaStreamWaitEvent(side_, ev_fork_, 0);
          control_terms_kernel<<<grid_kt, kThreads, 0, side_>>>(K, S_, nu, fctl_, d_v_, d_ctl_);
          cudaEventRecord(ev_join_, side_);
          if (!stage_ok(validate, "control terms", error) ||
              (validate && !check(cudaStreamSynchronize(side_), "stage 'control terms'", error)))
            return false;
        }
        for (auto& c : p_.costs) {
          c.cost->cuda()->enqueue_cost(b, d_x_, d_v_, c.weight, d_cost_, d_term_, vs);
          if (!stage_ok(validate, "cost (" + c.cost->instance_name() + ")", error)) return false;
        }
        if (!staged_) cudaStreamWaitEvent(s, ev_join_, 0);
        enqueue_totals<true>(it);
        if (!stage_ok(validate, staged_ ? "totals and weights" : "totals", error)) return false;
      }
      record(3 + 4 * it);
      if (!staged_) {
        weights_kernel<<<nred_, kThreads, 0, s>>>(K, nred_, 1.0 / ps_.lambda, it == 0, d_total_, d_w_, part_, d_red_,
                                                  d_counters_ + T, d_diag_);
        if (!stage_ok(validate, "weights", error)) return false;
      }
      if (nu <= 4)
        update_kernel<4><<<dim3(T, chunks_), update_threads_, 0, s>>>(K, S_, nu, kUpdateChunk, d_w_, d_v_, d_u_, d_keep_,
                                                               d_red_, d_upart_, d_counters_);
      else
        update_kernel<kMaxControlDim><<<dim3(T, chunks_), kThreads, 0, s>>>(K, S_, nu, kUpdateChunk, d_w_, d_v_, d_u_,
                                                                            d_keep_, d_red_, d_upart_, d_counters_);
      if (!stage_ok(validate, "update", error)) return false;
      record(4 + 4 * it);
    }
    if (presample_) {
      // Side branch (low priority): the next replay's first noise
      // (IterationBlock I), drawn while the smoother and the finish run on
      // a nearly idle card; joined at the end of the graph.
      cudaEventRecord(ev_pfork_, s);
      cudaStreamWaitEvent(side2_, ev_pfork_, 0);
      p_.sampler->cuda()->enqueue_sample(next_batch_, d_eps_, static_cast<void*>(side2_));
      cudaEventRecord(ev_pjoin_, side2_);
      if (!stage_ok(validate, "sample ahead (" + p_.sampler->instance_name() + ")", error) ||
          (validate && !check(cudaStreamSynchronize(side2_), "stage 'sample ahead'", error)))
        return false;
    }
    if (vis_n_ > 0) {
      // States of the last update's rollouts: d_x_ is not written after the loop.
      const long long n = static_cast<long long>(vis_n_) * (T + 1) * ps_.nx;
      const int grid = static_cast<int>(std::min<long long>((n + kThreads - 1) / kThreads, 1024));
      gather_rollouts_kernel<<<grid, kThreads, 0, s>>>(vis_n_, T + 1, ps_.nx, S_, d_vis_idx_, d_x_, d_vis_);
      if (!stage_ok(validate, "gather of the recorded rollouts", error)) return false;
    }
    if (p_.smoother) {
      p_.smoother->cuda()->enqueue_smooth(d_u_, T, nu, d_hist_, d_hist_len_, ps_.history_length, vs);
      if (!stage_ok(validate, "smooth (" + p_.smoother->instance_name() + ")", error)) return false;
    }
    p_.dynamics->cuda()->enqueue_clamp(seq_batch_, d_u_, vs);
    if (!stage_ok(validate, "clamp of the nominal sequence", error)) return false;
    // The output block: written to mapped pinned memory by finish itself, or copied.
    finish_kernel<<<1, kThreads, 0, s>>>(T, nu, d_keep_, d_u_, d_diag_, d_out_u_, host_out_dev_);
    if (!host_out_dev_) cudaMemcpyAsync(h_out_, d_out_, out_bytes_, cudaMemcpyDeviceToHost, s);
    if (!stage_ok(validate, "finish", error)) return false;
    record(1 + 4 * I);
    if (presample_) cudaStreamWaitEvent(s, ev_pjoin_, 0);  // the noise drawn ahead, for the next replay
    return true;
  }

  void* refresh_host(std::size_t i) const {
    return refresh_off_[i] == std::size_t(-1) ? nullptr : h_refresh_ + refresh_off_[i];
  }
  const void* refresh_device(std::size_t i) const {
    return refresh_off_[i] == std::size_t(-1) ? nullptr : d_refresh_ + refresh_off_[i];
  }

  void read_stage_times() {
    StageTimes st;
    auto el = [&](int a, int b) {
      float ms = 0.f;
      cudaEventElapsedTime(&ms, events_[a], events_[b]);
      return static_cast<double>(ms);
    };
    for (int it = 0; it < ps_.iterations; ++it) {
      const int base = 4 * it;
      st.sample += el(base == 0 ? 0 : base, 1 + base);
      st.rollout += el(1 + base, 2 + base);
      st.cost += el(2 + base, 3 + base);
      st.update += el(3 + base, 4 + base);
    }
    st.smooth = el(4 * ps_.iterations, 1 + 4 * ps_.iterations);
    cudaGetLastError();  // a failed timing query must not look like a later stage's error
    const double total = times_.total;
    times_ = st;
    times_.total = total;
  }

  // Upload the cells that changed since the last replay: one span covering
  // every changed range (the grid is small; one copy beats many).
  void upload_map_changes() {
    if (!d_map_ || !p_.map) return;
    VoxelGrid& m = *p_.map;
    if (m.cell_count() != map_cells_) {
      if (!failed_ && logger_)
        logger_->error("cuda optimizer: the map's geometry changed after creation; the device copy keeps the "
                       "old grid (recreate the optimizer)");
      failed_ = true;
      return;
    }
    if (m.all_dirty()) {
      cudaMemcpyAsync(d_map_, m.data(), map_cells_, cudaMemcpyHostToDevice, stream_);
    } else if (!m.changes().empty()) {
      std::size_t lo = map_cells_, hi = 0;
      for (const auto& r : m.changes()) {
        lo = std::min(lo, r.first);
        hi = std::max(hi, r.last);
      }
      if (hi >= map_cells_) hi = map_cells_ - 1;
      if (lo <= hi) cudaMemcpyAsync(d_map_ + lo, m.data() + lo, hi - lo + 1, cudaMemcpyHostToDevice, stream_);
    } else {
      return;
    }
    m.clear_changes();
    map_version_ = m.version();
  }

  PipelinePlugins p_;
  ProblemSetup ps_;
  Logger* logger_ = nullptr;
  std::string sizes_;
  int S_ = 0;
  int nred_ = 1;
  cudaStream_t stream_ = nullptr;
  cudaStream_t side_ = nullptr;        // the graph's side branch (control terms)
  cudaEvent_t ev_fork_ = nullptr, ev_join_ = nullptr;
  cudaStream_t side2_ = nullptr;       // the graph's second side branch (noise drawn ahead)
  cudaEvent_t ev_pfork_ = nullptr, ev_pjoin_ = nullptr;
  bool presample_ = false;             // the next replay's first noise drawn on a side branch
  bool presample_valid_ = false;       // d_eps_ holds the noise of iteration presampled_for_
  std::uint64_t presampled_for_ = 0;
  float* d_eps_ = nullptr;             // that noise (T x nu x stride)
  DeviceBatch next_batch_;             // batch of IterationBlock I (the next replay's first update)
  const void* refresh_src_ = nullptr;  // device pointer of the mapped pinned refresh block (or null)
  bool refresh_in_kernel_ = false;     // the first kernel copies the refresh block (no copy node)
  char* host_out_dev_ = nullptr;       // device pointer of the mapped pinned output block (or null)
  bool staged_ = false;                // staged totals with the weights folded in (small K)
  int update_threads_ = 256;          // block size of the update (nu <= 4)
  int staged_blocks_ = 0;
  std::size_t staged_shmem_ = 0;
  int chunks_ = 1;                     // K slices of the update
  double* d_ctl_ = nullptr;            // control terms (T x stride)
  bool fused_sample_ = false;          // the sampler writes v = u + eps itself
  bool fused_rollout_ = false;         // the dynamics rolls out and costs in one kernel
  FusedCost fcost_{};
  FusedControl fctl_{};
  double* d_upart_ = nullptr;          // update slices (T x chunks x nu)
  unsigned int* d_counters_ = nullptr; // per step: slices done; [T]: weight blocks done
  Reduced* d_red_ = nullptr;           // W and the finite count (weights' last block)
  cudaGraph_t graph_ = nullptr;
  cudaGraphExec_t exec_ = nullptr;
  std::vector<void*> device_, pinned_;
  std::vector<CudaPart*> parts_;
  std::vector<DeviceBatch> batches_;
  DeviceBatch seq_batch_;
  IterationBlock* d_iter_ = nullptr;   // head of the refresh block
  IterationBlock* h_iter_ = nullptr;
  char* d_refresh_ = nullptr;          // refresh block: iteration blocks, then the parts' slices
  char* h_refresh_ = nullptr;
  std::size_t refresh_bytes_ = 0;
  std::vector<std::size_t> refresh_off_;  // per part (same order as parts_); -1: none
  float *d_v_ = nullptr, *d_x_ = nullptr, *d_u_ = nullptr, *d_keep_ = nullptr, *d_Ru_ = nullptr;
  float* d_nominal_ = nullptr;
  float* d_hist_ = nullptr;
  int* d_hist_len_ = nullptr;
  double *d_cost_ = nullptr, *d_term_ = nullptr, *d_total_ = nullptr, *d_w_ = nullptr, *d_c0_ = nullptr;
  ControlTerms* d_ct_ = nullptr;
  Partials part_{};
  std::size_t out_bytes_ = 0;
  void* d_out_ = nullptr;
  void* h_out_ = nullptr;
  DeviceDiag* d_diag_ = nullptr;
  const DeviceDiag* h_diag_ = nullptr;
  int vis_n_ = 0;                 // recorded rollouts (visualize_rollouts)
  int* d_vis_idx_ = nullptr;      // their indices
  float* d_vis_ = nullptr;        // gathered states, N x (T+1) x nx
  float* h_vis_ = nullptr;        // pinned copy (on request)
  float* h_u_ = nullptr;
  float* d_out_u_ = nullptr;
  std::int8_t* d_map_ = nullptr;
  std::size_t map_cells_ = 0;
  std::uint64_t map_version_ = 0;
  DeviceReference ref_{};
  bool stage_events_ = false;
  bool ungraphed_ = false;
  std::vector<cudaEvent_t> events_;
  bool failed_ = false;
  std::vector<float> host_u_, u0_, nom_x_, nom_v_, nom_states_;
  std::vector<double> weights_out_, costs_out_;
  float x0_[kMaxStateDim];
  OptimizerDiagnostics diag_;
  StageTimes times_;
};

}  // namespace

std::unique_ptr<Optimizer> create_cuda_optimizer(const ControllerSettings& settings,
                                                 const PipelinePlugins& plugins, std::string* error,
                                                 Logger* logger) {
  std::string why;
  ProblemSetup setup;
  if (!prepare_problem(settings, plugins, &setup, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  auto opt = std::make_unique<CudaOptimizer>(plugins, setup, logger);
  if (!opt->init(&why)) {
    if (error) *error = why;
    return nullptr;
  }
  return opt;
}

}  // namespace mppi
