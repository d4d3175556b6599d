// navigation_device.cuh - the device side of quadrotor_navigation, header-only,
// so that the unfused kernel (navigation_cuda.cu) and a dynamics' fused rollout
// (quadrotor_cuda.cu, key kNavFusedKey) evaluate the same function. The state
// is read through an accessor x(i) (strided global memory or registers).
// Same formula and order of operations as the CPU path (no FMA contraction
// where the CPU has none).
#pragma once

#include <cuda_runtime.h>

#include "mppi/cuda.hpp"
#include "navigation_cost_math.hpp"

namespace mppi::plugins::nav_device {

/// The fusion key of this layout: NavStatic (frozen) + quad::NavCostParams (device).
inline constexpr const char* kNavFusedKey = "mppi.quadrotor_navigation/2";

struct NavStatic {
  int use_map;
  float collision_radius;
  float terminal_weight;
  float clearance_radius;
};

__device__ __forceinline__ int cell_at(const DeviceMap& m, float x, float y, float z) {
  const float fx = (x - m.origin[0]) * m.inv_resolution[0], fy = (y - m.origin[1]) * m.inv_resolution[1],
              fz = (z - m.origin[2]) * m.inv_resolution[2];
  if (!(fx >= 0.f && fy >= 0.f && fz >= 0.f)) return m.outside;
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  if (ix >= m.size[0] || iy >= m.size[1] || iz >= m.size[2]) return m.outside;
  return m.cells[(static_cast<long long>(iz) * m.size[1] + iy) * m.size[0] + ix];
}

__device__ __forceinline__ void map_terms(const DeviceMap& m, const quad::NavCostParams& P, float radius, float x,
                                          float y, float z, float* collides, float* penalty) {
  const float lim = 1e7f;
  if (!(fabsf(x) < lim && fabsf(y) < lim && fabsf(z) < lim)) {
    const int so = m.outside + 1;
    *collides = P.cell_collides[so];
    *penalty = P.cell_penalty[so];
    return;
  }
  int sl = cell_at(m, x, y, z) + 1;
  float c = P.cell_collides[sl], p = P.cell_penalty[sl];
  if (radius > 0.f) {
    const float off[6][3] = {{radius, 0, 0}, {-radius, 0, 0}, {0, radius, 0},
                             {0, -radius, 0}, {0, 0, radius}, {0, 0, -radius}};
#pragma unroll
    for (int i = 0; i < 6; ++i) {
      sl = cell_at(m, x + off[i][0], y + off[i][1], z + off[i][2]) + 1;
      c = fmaxf(c, P.cell_collides[sl]);
      p = fmaxf(p, P.cell_penalty[sl]);
    }
  }
  *collides = c;
  *penalty = p;
}

// quad::wrap_angle_fast and quad::cos_abs_below with every operation rounded
// separately (no FMA contraction), so that the GPU matches the CPU bit for bit.
__device__ __forceinline__ float clamp_4e6(float y) { return y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y); }
__device__ __forceinline__ float wrap_fast_rn(float a) {
  const float kRound = 12582912.0f;
  const float y = clamp_4e6(__fmul_rn(a, 0.159154943091895336f));
  const float j = __fsub_rn(__fadd_rn(y, kRound), kRound);
  const float r = __fsub_rn(a, __fmul_rn(j, 6.28125f));
  return __fsub_rn(r, __fmul_rn(j, 1.93530717958e-3f));
}
__device__ __forceinline__ bool cos_abs_below_rn(float a, float acos_threshold) {
  const float kRound = 12582912.0f;
  const float y = clamp_4e6(__fmul_rn(a, 0.318309886183790672f));
  const float j = __fsub_rn(__fadd_rn(y, kRound), kRound);
  float u = __fsub_rn(a, __fmul_rn(j, 3.140625f));
  u = __fsub_rn(u, __fmul_rn(j, 9.67653589793e-4f));
  return fabsf(u) > acos_threshold;
}

template <class X>
__device__ __forceinline__ float goal_term(const quad::NavCostParams& P, X x) {
  // Non-zero weights in ascending index: the CPU's active list, read at replay
  // time (the slow/fast switch may change which entries are active).
  float acc = 0.f;
#pragma unroll
  for (int i = 0; i < quad::kStateDim; ++i) {
    if (P.q[i] != 0.f) {
      const float d0 = __fsub_rn(x(i), P.x_des[i]);
      float d = d0;
      if (i == quad::kPsi) d = wrap_fast_rn(d0);  // quad::wrap_angle_fast, no FMA
      acc = __fadd_rn(acc, __fmul_rn(__fmul_rn(P.q[i], d), d));
    }
    // The optional linear tail of the horizontal part (quad::nav_position_tail).
    if (i == quad::kY && P.pos_linear_sq > 0.f && acc > P.pos_linear_sq)
      acc = __fsub_rn(__fmul_rn(2.f, __fsqrt_rn(__fmul_rn(acc, P.pos_linear_sq))), P.pos_linear_sq);
  }
  return acc;
}

/// The running cost q(x[t+1]) (float, before the weight).
template <class X>
__device__ __forceinline__ float running_cost(const DeviceMap& map, const quad::NavCostParams& P,
                                              const NavStatic& st, X x) {
  const float acc = goal_term(P, x);
  const float z = x(quad::kZ), vx = x(quad::kVx), vy = x(quad::kVy), vz = x(quad::kVz);
  const float v2 = __fadd_rn(__fadd_rn(__fmul_rn(vx, vx), __fmul_rn(vy, vy)), __fmul_rn(vz, vz));
  const float c2 = (v2 > P.v_max_sq || cos_abs_below_rn(x(quad::kPhi), P.acos_min_cos) ||
                    cos_abs_below_rn(x(quad::kTheta), P.acos_min_cos) || z > P.ceiling)
                       ? 1.f
                       : 0.f;
  const bool finite = fabsf(acc) <= 3.4e38f;
  const float part = finite ? __fadd_rn(acc, __fmul_rn(c2, P.w_limits)) : P.w_collision + P.w_limits;
  const float ground = z < P.ground_height ? 1.f : 0.f;
  if (!finite) return part;
  const float cw = __fmul_rn(P.w_collision, __fadd_rn(1.f, __fmul_rn(v2, P.collision_speed_inv_sq)));
  if (!st.use_map) return __fadd_rn(part, __fmul_rn(cw, ground));
  float c, p;
  map_terms(map, P, st.collision_radius, x(quad::kX), x(quad::kY), z, &c, &p);
  const float c1 = ground != 0.f ? 1.f : c;
  const float o = __fadd_rn(__fadd_rn(part, __fmul_rn(cw, c1)), p);
  if (P.w_clearance > 0.f && st.clearance_radius > 0.f) {
    // The clearance ring (quad::clearance_offset), summed in the CPU's order.
    float share = 0.f;
#pragma unroll
    for (int i = 0; i < quad::kClearancePoints; ++i) {
      float d[3];
      quad::clearance_offset(i, st.clearance_radius, d);
      const float lim = 1e7f;
      const float px = __fadd_rn(x(quad::kX), d[0]), py = __fadd_rn(x(quad::kY), d[1]), pz = __fadd_rn(z, d[2]);
      const int sl = (fabsf(px) < lim && fabsf(py) < lim && fabsf(pz) < lim) ? cell_at(map, px, py, pz) + 1
                                                                                : map.outside + 1;
      share = __fadd_rn(share, P.cell_collides[sl]);
    }
    share = __fmul_rn(share, 1.f / quad::kClearancePoints);
    return __fadd_rn(o, __fmul_rn(P.w_clearance, share));
  }
  return o;
}

/// The terminal cost phi(x[T]) (float, before the weight); only called when
/// st.terminal_weight != 0.
template <class X>
__device__ __forceinline__ float terminal_cost(const quad::NavCostParams& P, const NavStatic& st, X x) {
  const float g = goal_term(P, x);
  return (g == g) ? __fmul_rn(st.terminal_weight, g) : P.w_collision;
}

}  // namespace mppi::plugins::nav_device
