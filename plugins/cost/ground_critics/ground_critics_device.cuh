// ground_critics_device.cuh - the device side of the ground critics, one
// block of rollouts at a time: the body of this cost's own kernel
// (ground_critics_cuda.cu) and of any fused kernel that evaluates the critics
// inline (the ground dynamics' rollout with costs, FusedCost key
// kGroundCriticsFusedKey). Header-only; include from .cu files compiled with
// --fmad=false (the CPU path's float operations).
#pragma once

#include <cuda_runtime.h>

#include "ground_critics_math.hpp"
#include "mppi/cuda.hpp"

namespace mppi::ground {

/// FusedCost::key of the critics: params is the device CriticParams (the
/// critic's refresh slice), no statics.
inline constexpr const char* kGroundCriticsFusedKey = "mppi.ground_critics/1";

struct CriticLane {
  const float* x;  // x + k: x_{t+1} element i at x[((t + 1) * nx + i) * s]
  const float* v;  // v + k: u_t element j at v[(t * nu + j) * s]
  long long s;
  int nx, nu;
  __device__ float X(int t, int i) const { return x[(static_cast<long long>(t + 1) * nx + i) * s]; }
  __device__ float V(int t, int j) const { return v[(static_cast<long long>(t) * nu + j) * s]; }
  __device__ float vel(const CriticParams& P, int a, int t) const {
    return P.vsrc[a] == kFromState ? X(t, P.vidx[a]) : P.vsrc[a] == kFromControl ? V(t, P.vidx[a]) : 0.f;
  }
  __device__ float yaw(const CriticParams& P, int t) const { return P.iyaw >= 0 ? X(t, P.iyaw) : 0.f; }
};

/// One critic over a block of rollouts: blockDim.x rollouts (rollout
/// blockIdx.x * blockDim.x + threadIdx.x) x blockDim.y time slots. Adds
/// weight * (per-step cost) to out(t, k) (T x stride doubles). The per-step
/// critics score blockDim.y steps of a rollout in parallel; a total that
/// cost_power > 1 needs is summed by slot 0 in step order (the CPU's order, so
/// the same float). path_follow (one terminal term) and path_align (a walk
/// along the path) run in slot 0 alone. `part` is shared memory of
/// blockDim.x * blockDim.y floats. Every thread of the block must call it
/// (it synchronises the block; it returns with no barrier pending, but a
/// caller that reuses `part` afterwards must synchronise first).
__device__ __forceinline__ void critic_block(const DeviceBatch& b, const CriticParams* Pd, const float* x,
                                             const float* v, double weight, double* out, float* part) {
  const int lanes = static_cast<int>(blockDim.x), slots = static_cast<int>(blockDim.y);
  const int lane = static_cast<int>(threadIdx.x), slot = static_cast<int>(threadIdx.y);
  const int k = static_cast<int>(blockIdx.x) * lanes + lane;
  const CriticParams P = *Pd;
  const int T = b.horizon;
  if (T <= 0 || (P.gate == kGateHost && !P.active)) return;  // the same for the whole block
  const bool live = k < b.rollouts;
  const long long s = b.stride;
  const CriticLane L{x + (live ? k : 0), v + (live ? k : 0), s, b.nx, b.nu};
  const bool open = live && (P.gate != kGateLane || gate_open(P, L.X(0, P.ix), L.X(0, P.iy), L.yaw(P, 0)));
  double* o = out + k;
  if (P.kind == kPathFollow) {
    if (open && slot == 0)
      o[static_cast<long long>(T - 1) * s] += weight * static_cast<double>(follow_terminal(P, L.X(T - 1, P.ix),
                                                                                           L.X(T - 1, P.iy)));
    return;
  }
  if (P.kind == kPathAlign) {
    if (!open || slot != 0) return;
    const int n = P.path_size < b.iter->reference.path_size ? P.path_size : b.iter->reference.path_size;
    const int samples = align_samples(P, T);
    if (!b.path || n < 1 || P.path_start >= n || samples == 0) return;
    const float inv_s = 1.f / static_cast<float>(samples);
    float f = P.weight;
    for (int pass = P.power > 1 ? 0 : 1; pass < 2; ++pass) {
      AlignWalk w;
      align_begin(P, b.path, n, L.X(0, P.ix), L.X(0, P.iy), &w);
      float a = 0.f;
      for (int i = 1; i <= samples; ++i) {
        const int t = i * P.point_step;
        const float c = align_sample(P, b.path, n, L.X(t, P.ix), L.X(t, P.iy), L.yaw(P, t), inv_s, &w);
        if (pass == 0) a += c;
        else o[static_cast<long long>(t) * s] += weight * static_cast<double>(c * f);
      }
      if (pass == 0) f = power_factor(P.weight, P.power, a);
    }
    return;
  }
  const float inv_T = 1.f / static_cast<float>(T);
  auto term = [&](int t) {
    return step_term(P, L.X(t, P.ix), L.X(t, P.iy), L.yaw(P, t), L.vel(P, 0, t), L.vel(P, 1, t), L.vel(P, 2, t),
                     inv_T);
  };
  float f = P.weight;
  if (P.power > 1) {  // every thread of the block takes this branch (P is the block's)
    float total = 0.f;
    for (int base = 0; base < T; base += slots) {
      const int t = base + slot;
      part[slot * lanes + lane] = open && t < T ? term(t) : 0.f;
      __syncthreads();
      if (slot == 0)
        for (int j = 0; j < slots && base + j < T; ++j) total += part[j * lanes + lane];
      __syncthreads();
    }
    if (slot == 0) part[lane] = power_factor(P.weight, P.power, total);
    __syncthreads();
    f = part[lane];
  }
  if (!open) return;
  for (int t = slot; t < T; t += slots) o[static_cast<long long>(t) * s] += weight * static_cast<double>(term(t) * f);
}

}  // namespace mppi::ground
