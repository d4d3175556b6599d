// obstacles_device.cuh - the device side of the `obstacles` cost, one block of
// rollouts at a time: the body of this cost's own kernel (obstacles_cuda.cu)
// and of any fused kernel that evaluates the cost inline (the ground
// dynamics' rollout with costs, FusedCost key kObstaclesFusedKey).
// Header-only; include from .cu files compiled with --fmad=false (the CPU
// path's float operations).
#pragma once

#include <cuda_runtime.h>

#include "mppi/costmap2d/device_costmap.hpp"
#include "mppi/cuda.hpp"
#include "obstacles_math.hpp"

namespace mppi::obstacles {

/// FusedCost::key of the cost: params is the device ObstacleParams (the
/// cost's refresh slice), statics a costmap2d::DeviceCostmapView whose cells
/// are the cost's device costmap.
inline constexpr const char* kObstaclesFusedKey = "mppi.costmap_obstacles/1";

/// Shared memory of obstacles_block(): the term tables of the cost, the
/// per-slot terms (blockDim.x * blockDim.y floats) and each rollout's first
/// colliding step (blockDim.x ints).
struct ObstaclesShared {
  float* term;    ///< 2 x 512 floats: tables.term[0] then tables.term[1]
  float* part;
  int* first_hit;
};

struct ObstaclePose {
  const float* x;
  long long s;
  int nx;
  __device__ float X(int t, int i) const { return x[(static_cast<long long>(t + 1) * nx + i) * s]; }
};

__device__ __forceinline__ bool obstacle_step(const costmap2d::DeviceCostmapView& m, const ObstacleParams& P,
                                              const float* term0, const float* term1, const ObstaclePose& L, int t,
                                              int g, float* a) {
  *a = 0.f;
  if (t % P.point_step != 0) return false;
  const float yaw = P.consider_footprint ? L.X(t, P.iyaw) : 0.f;
  return eval_pose(m, P, term0, term1, L.X(t, P.ix), L.X(t, P.iy), yaw, g, a);
}

/// The cost over a block of rollouts: blockDim.x rollouts (rollout
/// blockIdx.x * blockDim.x + threadIdx.x) x blockDim.y time slots. Adds
/// weight * (per-step cost) to out(t, k) (T x stride doubles). The steps of a
/// rollout are scored blockDim.y at a time in parallel; the running total is
/// summed by slot 0 in step order (the CPU's order, so the same float), and
/// the first colliding step is the smallest colliding t. Every thread of the
/// block must call it (it synchronises the block; a caller that reuses the
/// shared memory afterwards must synchronise first).
__device__ __forceinline__ void obstacles_block(const DeviceBatch& b, const costmap2d::DeviceCostmapView& m,
                                                const ObstacleParams* Pd, const float* x, double weight,
                                                double* out, const ObstaclesShared& sh) {
  const int lanes = static_cast<int>(blockDim.x), slots = static_cast<int>(blockDim.y);
  const int lane = static_cast<int>(threadIdx.x), slot = static_cast<int>(threadIdx.y);
  const int tid = slot * lanes + lane;
  for (int i = tid; i < 2 * 256; i += lanes * slots) {
    sh.term[i] = (&Pd->tables.term[0][0][0])[i];
    sh.term[2 * 256 + i] = (&Pd->tables.term[1][0][0])[i];
  }
  const float* term0 = sh.term;
  const float* term1 = sh.term + 2 * 256;
  const int T = b.horizon;
  if (slot == 0) sh.first_hit[lane] = T;
  __syncthreads();
  const int k = static_cast<int>(blockIdx.x) * lanes + lane;
  const bool live = k < b.rollouts && T > 0;
  const ObstacleParams& P = *Pd;
  const long long s = b.stride;
  const ObstaclePose L{x + (live ? k : 0), s, b.nx};
  const int g = !live ? 0 : P.gate == kGateHost ? P.near : (near_goal(P, L.X(0, P.ix), L.X(0, P.iy)) ? 1 : 0);
  float total = 0.f;  // slot 0's running sum
  for (int base = 0; base < T; base += slots) {
    const int t = base + slot;
    float a = 0.f;
    if (live && t < T && obstacle_step(m, P, term0, term1, L, t, g, &a)) atomicMin(&sh.first_hit[lane], t);
    sh.part[slot * lanes + lane] = a;
    __syncthreads();
    if (slot == 0)
      for (int j = 0; j < slots && base + j < T; ++j) total += sh.part[j * lanes + lane];
    __syncthreads();
  }
  // Every thread reaches this barrier (no return above it).
  if (slot == 0) sh.part[lane] = power_factor(P.power, total);
  __syncthreads();
  if (!live) return;
  const int hit = sh.first_hit[lane];
  double* o = out + k;
  if (hit < T) {
    if (slot == 0) {
      float score = P.collision_score;
      for (int i = 1; i < P.power; ++i) score *= P.collision_score;
      o[static_cast<long long>(hit) * s] += weight * static_cast<double>(score);
    }
    return;
  }
  const float f = sh.part[lane];
  for (int t = slot; t < T; t += slots) {
    float a = 0.f;
    obstacle_step(m, P, term0, term1, L, t, g, &a);
    o[static_cast<long long>(t) * s] += weight * static_cast<double>(a * f);
  }
}

}  // namespace mppi::obstacles
