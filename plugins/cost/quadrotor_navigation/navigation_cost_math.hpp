// The quadrotor navigation cost of the paper for one state, header-only and
// MPPI_HD so that a CUDA kernel can evaluate exactly what the CPU path does.
//
//   q(x) = (x - x_des)' Q (x - x_des) + w_collision (1 + |v|^2 / v_c^2) C1 + w_limits C2 [+ unknown penalty]
//   (v_c: collision_speed; 1/v_c^2 = 0 when off)
//   C1 = (z < ground_height) or (the map cell at the position counts as occupied)
//   C2 = (|v| > v_max) or (|cos phi| < min_cos) or (|cos theta| < min_cos) or (z > ceiling)
//   [+ w_clearance * (share of the kClearancePoints points at clearance_radius around the
//      position whose cells count as occupied)]
//
// The yaw error is wrapped to [-pi, pi] (quad::wrap_angle_fast; only its square counts). The map lookup happens outside this
// function: the caller passes the cell value (free 0, occupied 1, unknown -1)
// and the per-cell tables decide how it counts (unknown_policy).
#pragma once

#include <cmath>
#include <cstdint>

#include "mppi/quadrotor/model.hpp"

namespace mppi {
namespace quad {

/// Everything the per-state cost needs, refreshed with each Reference.
struct NavCostParams {
  float q[kStateDim];      ///< diagonal of the active Q
  float x_des[kStateDim];  ///< desired state (position and yaw; zeros elsewhere)
  float w_collision = 1e8f;
  float w_limits = 1e5f;
  float ground_height = 0.f;
  float ceiling = 8.5f;
  float v_max_sq = 1.5f * 1.5f;
  float min_cos = 0.1f;
  float acos_min_cos = 1.47062890563f;  ///< acos(min_cos), set with min_cos
  /// Per cell value c in {-1, 0, 1} (index c + 1): does it count as a
  /// collision (0/1), and what extra penalty it adds.
  float cell_collides[3] = {0.f, 0.f, 1.f};
  float cell_penalty[3] = {0.f, 0.f, 0.f};
  /// Horizontal part p = q_x e_x^2 + q_y e_y^2 above this turns linear in the
  /// distance (pseudo-Huber: 2 sqrt(p * pos_linear_sq) - pos_linear_sq; C1-continuous).
  /// 0 = off (the paper's quadratic goal term).
  float pos_linear_sq = 0.f;
  /// Weight of the clearance term: w_clearance * (occupied share of the points
  /// of clearance_offset() around the position); 0 = off.
  float w_clearance = 0.f;
  /// 1 / collision_speed^2: C1 weighs w_collision * (1 + |v|^2 * this); 0 = off.
  float collision_speed_inv_sq = 0.f;
};

/// The clearance ring: kClearancePoints unit offsets (8 horizontal directions,
/// axes and diagonals, then up and down), scaled by clearance_radius.
inline constexpr int kClearancePoints = 10;
MPPI_HD void clearance_offset(int i, float r, float* d) {
  const float h = 0.70710678118654752f * r;
  const float t[kClearancePoints][3] = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {h, h, 0},
                                        {-h, h, 0}, {h, -h, 0}, {-h, -h, 0}, {0, 0, r}, {0, 0, -r}};
  d[0] = t[i][0];
  d[1] = t[i][1];
  d[2] = t[i][2];
}

/// The goal term's position part after the optional linear tail.
MPPI_HD float nav_position_tail(float p, float lin_sq) {
  return (lin_sq > 0.f && p > lin_sq) ? 2.f * std::sqrt(p * lin_sq) - lin_sq : p;
}

/// |cos a| < cos(acos_threshold), evaluated without a cosine: reduce a to
/// [-pi/2, pi/2] (Cody-Waite, rounding by the 1.5 * 2^23 trick; needs strict
/// float semantics) and compare |a'| with acos_threshold. NaN gives false.
MPPI_HD bool cos_abs_below(float a, float acos_threshold) {
  const float kRound = 12582912.0f;
  float y = a * 0.318309886183790672f;  // 1/pi
  y = y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y);
  const float j = (y + kRound) - kRound;
  float u = a - j * 3.140625f;
  u = u - j * 9.67653589793e-4f;
  return std::fabs(u) > acos_threshold;
}

/// Goal term (x - x_des)' Q (x - x_des) with the yaw error wrapped.
MPPI_HD float nav_goal_term(const NavCostParams& P, const float* x) {
  float acc = 0.f;
  for (int i = 0; i < kStateDim; ++i) {
    if (P.q[i] != 0.f) {  // (the CPU path skips zero weights too)
      float d = x[i] - P.x_des[i];
      if (i == kPsi) d = wrap_angle_fast(d);  // only d^2 matters
      acc += P.q[i] * d * d;
    }
    if (i == kY) acc = nav_position_tail(acc, P.pos_linear_sq);  // x, y come first
  }
  return acc;
}

/// Running cost of one state given the map cell at its position.
/// A non-finite state costs w_collision + w_limits.
MPPI_HD float nav_state_cost(const NavCostParams& P, const float* x, int cell) {
  const float goal = nav_goal_term(P, x);
  if (!(goal == goal) || !(std::fabs(goal) <= 3.4e38f))  // NaN or inf state
    return P.w_collision + P.w_limits;
  const float z = x[kZ];
  const float v2 = x[kVx] * x[kVx] + x[kVy] * x[kVy] + x[kVz] * x[kVz];
  const bool c2 = v2 > P.v_max_sq || cos_abs_below(x[kPhi], P.acos_min_cos) ||
                  cos_abs_below(x[kTheta], P.acos_min_cos) || z > P.ceiling;
  const int ci = cell < -1 ? 0 : (cell > 1 ? 2 : cell + 1);
  const float c1 = (z < P.ground_height) ? 1.f : P.cell_collides[ci];
  const float cw = P.w_collision * (1.f + v2 * P.collision_speed_inv_sq);
  // Summation order matches the vectorised CPU path.
  float s = goal + (c2 ? P.w_limits : 0.f);
  s = s + cw * c1;
  return s + P.cell_penalty[ci];
}

}  // namespace quad
}  // namespace mppi
