// mppi/ground/models.hpp - the ground-robot motion models, header-only.
//
// Shared by the ground dynamics plugins (plugins/dynamics/ground: their CPU
// lane loops and their CUDA kernels), so that both backends evaluate the same
// arithmetic. Every function the hot paths call is MPPI_HD and written with
// +, -, *, / and comparisons only (sin/cos are the polynomial sincos() below),
// so the host (ISO C++, -ffp-contract=off) and the device (nvcc --fmad=false,
// IEEE division) round every operation alike: the results are bit-identical.
// The one transcendental that is not (exp, for the actuator lag) is evaluated
// on the host only, in double, by make_step_constants().
//
// Models (pose x, y [m], heading theta [rad], world ENU, planar):
//   kDiffDrive  u = [vx, wz]:      x' = vx cos th, y' = vx sin th, th' = wz
//   kOmni       u = [vx, vy, wz]:  x' = vx cos th - vy sin th,
//                                  y' = vx sin th + vy cos th, th' = wz
//   kAckermann  u = [vx, s]:       x' = vx cos th, y' = vx sin th, th' = vx kappa,
//               kappa = tan(s) / wheelbase (s = steering angle) or kappa = s
//               (s = curvature)
//   kWheels     u = [wl, wr]:      x' = r/2 (wl + wr) cos th, y' = r/2 (wl + wr) sin th,
//                                  th' = r/L (wl - wr)
// The m = nu control channels are velocity commands. With reached velocities
// in the state (acceleration limits or actuator lag on), each step first moves
// the reached velocity v toward the command c (reach()), then integrates the
// pose with the new reached velocity (explicit Euler on the pose); without
// them the pose is integrated with the command itself.
#pragma once

#include <cmath>

// Same definition as mppi/philox.hpp and mppi/quadrotor/model.hpp (identical
// redefinitions are legal). MPPI_HD implies inline.
#ifndef MPPI_HD
#if defined(__CUDACC__)
#define MPPI_HD __host__ __device__ __forceinline__
#else
#define MPPI_HD inline
#endif
#endif
// The hot functions are always inlined on the host too (GCC would otherwise
// call sincos() per lane and leave the lane loops scalar).
#if defined(__CUDACC__)
#define MPPI_GROUND_FN __host__ __device__ __forceinline__
#else
#define MPPI_GROUND_FN inline __attribute__((always_inline))
#endif

namespace mppi {
namespace ground {

enum Model : int { kDiffDrive = 0, kOmni = 1, kAckermann = 2, kWheels = 3 };

inline constexpr int kPoseDim = 3;       ///< x, y, theta
inline constexpr int kMaxChannels = 3;   ///< velocity channels (= nu) of the largest model
inline constexpr int kMaxStateDim = kPoseDim + kMaxChannels + 1;  ///< pose, reached velocities, delay flag
inline constexpr int kMaxDelaySteps = 32;  ///< the longest command delay, in controller steps

/// What a model is, constant over a run (frozen into the CUDA graph).
struct ModelParams {
  int model = kDiffDrive;
  int channels = 2;          ///< m = nu
  int velocity_states = 0;   ///< 1: reached velocities at x[3 .. 3+m)
  int delay_flag = -1;       ///< index of the delay_pending element, -1: no command delay
  int delay_steps = 0;       ///< D: commands in flight when a state is measured
  int steer_angle = 1;       ///< kAckermann: 1 s is the steering angle, 0 the curvature
  float inv_wheelbase = 1.f; ///< kAckermann, angle mode [1/m]
  float half_radius = 0.5f;  ///< kWheels: r / 2 [m]
  float radius_over_track = 1.f;  ///< kWheels: r / L [-]
  float lo[kMaxChannels] = {0.f, 0.f, 0.f};  ///< command bounds (projection)
  float hi[kMaxChannels] = {0.f, 0.f, 0.f};
  /// Acceleration bounds per channel, positive magnitudes [unit/s]: `up`
  /// while |v| grows, `down` while it shrinks; infinity: none.
  float acc_up[kMaxChannels] = {0.f, 0.f, 0.f};
  float acc_down[kMaxChannels] = {0.f, 0.f, 0.f};
};

/// What a step of length dt derives from the parameters (per call on the
/// CPU, per capture on the GPU; both from make_step_constants()).
struct StepConstants {
  float dt = 0.f;
  int lag = 0;      ///< first-order actuator lag on
  float alpha = 1;  ///< lag: 1 - exp(-dt / tau)
  float up[kMaxChannels] = {0.f, 0.f, 0.f};    ///< acc_up * dt
  float down[kMaxChannels] = {0.f, 0.f, 0.f};  ///< acc_down * dt
};

/// Host only: the constants of a step of dt seconds with actuator time
/// constant tau [s] (0: no lag).
inline StepConstants make_step_constants(const ModelParams& P, float dt, double tau) {
  StepConstants c;
  c.dt = dt;
  c.lag = tau > 0.0 ? 1 : 0;
  c.alpha = c.lag ? static_cast<float>(1.0 - std::exp(-static_cast<double>(dt) / tau)) : 1.f;
  for (int j = 0; j < kMaxChannels; ++j) {
    c.up[j] = P.acc_up[j] * dt;
    c.down[j] = P.acc_down[j] * dt;
  }
  return c;
}

MPPI_GROUND_FN float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

/// sin and cos of a, branch-free (vectorises over lanes with SSE2; the same
/// floats on the device). Reduction by pi/2 in three parts (Cody-Waite),
/// minimax polynomials on [-pi/4, pi/4]; absolute error below 1e-7 for
/// |a| < 1e4. Needs strict float semantics (no -ffast-math).
MPPI_GROUND_FN void sincos(float a, float* s_out, float* c_out) {
  const float kRound = 12582912.0f;  // 1.5 * 2^23: (y + kRound) - kRound rounds y to an integer
  float y = a * 0.636619772367581343f;  // 2 / pi
  y = y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y);
  y = y == y ? y : 0.f;  // NaN: keep the conversion defined (the result stays NaN through r)
  const float j = (y + kRound) - kRound;
  const int q = static_cast<int>(j);
  float r = a - j * 1.5703125f;
  r = r - j * 4.8375129699707031e-4f;
  r = r - j * 7.5497899548918821e-8f;
  r = r > 1.f ? 1.f : (r < -1.f ? -1.f : r);
  const float r2 = r * r;
  const float sp = r + r * r2 * (-1.6666654611e-1f + r2 * (8.3321608736e-3f + r2 * -1.9515295891e-4f));
  const float cp = 1.0f - 0.5f * r2 +
                   r2 * r2 * (4.166664568298827e-2f + r2 * (-1.388731625493765e-3f + r2 * 2.443315711809948e-5f));
  const bool swap = (q & 1) != 0;
  const float s = swap ? cp : sp;
  const float c = swap ? sp : cp;
  *s_out = (q & 2) != 0 ? -s : s;
  *c_out = ((q + 1) & 2) != 0 ? -c : c;
}

/// The reached velocity after one step: from v toward the command c, through
/// the first-order lag (target v + (c - v) alpha) when on, then with the
/// change bounded by the acceleration limits: |v| growing (v > 0 and the
/// change positive, v < 0 and negative, or v == 0) by `up`, shrinking by
/// `down`. A change within the bounds gives the target exactly.
MPPI_GROUND_FN float reach(float v, float c, int lag, float alpha, float up, float down) {
  const float target = lag ? v + (c - v) * alpha : c;
  const float d = target - v;
  const float lo = v > 0.f ? -down : -up;
  const float hi = v < 0.f ? down : up;
  const float dc = clampf(d, lo, hi);
  return dc == d ? target : v + dc;
}

/// Pose rates (x', y', theta') of model M at heading th under velocities
/// w0..w2 (the command, or the reached velocities; w2 only for kOmni).
template <int M>
MPPI_GROUND_FN void pose_rates(const ModelParams& P, float th, float w0, float w1, float w2, float* dx, float* dy,
                        float* dth) {
  float s, c;
  sincos(th, &s, &c);
  if (M == kOmni) {
    *dx = w0 * c - w1 * s;
    *dy = w0 * s + w1 * c;
    *dth = w2;
  } else if (M == kWheels) {
    const float v = P.half_radius * (w0 + w1);
    *dx = v * c;
    *dy = v * s;
    *dth = P.radius_over_track * (w0 - w1);
  } else {
    float rate = w1;  // kDiffDrive: wz
    if (M == kAckermann) {
      float kappa = w1;  // curvature mode
      float ss, cs;
      sincos(w1, &ss, &cs);  // |steering angle| < pi/2 (min_turning_radius): cs > 0
      kappa = P.steer_angle ? ss / cs * P.inv_wheelbase : kappa;
      rate = w0 * kappa;
    }
    *dx = w0 * c;
    *dy = w0 * s;
    *dth = rate;
  }
}

/// One step of model M (VS: with reached velocities v0..v2) in place under
/// the command u0..u2 (v2, u2 only for kOmni). Branch-free for a given M
/// and VS, so that a loop over lanes vectorises.
template <int M, bool VS>
MPPI_GROUND_FN void step_model(const ModelParams& P, const StepConstants& C, float& x, float& y, float& th, float& v0,
                        float& v1, float& v2, float u0, float u1, float u2) {
  float w0 = u0, w1 = u1, w2 = u2;
  if (VS) {
    w0 = reach(v0, u0, C.lag, C.alpha, C.up[0], C.down[0]);
    w1 = reach(v1, u1, C.lag, C.alpha, C.up[1], C.down[1]);
    if (M == kOmni) w2 = reach(v2, u2, C.lag, C.alpha, C.up[2], C.down[2]);
  }
  float dx, dy, dth;
  pose_rates<M>(P, th, w0, w1, w2, &dx, &dy, &dth);
  x = x + C.dt * dx;
  y = y + C.dt * dy;
  th = th + C.dt * dth;
  if (VS) {
    v0 = w0;
    v1 = w1;
    if (M == kOmni) v2 = w2;
  }
}

/// One step of one lane: s = [x, y, theta, (reached velocities)] in place
/// under the command u (m values); step_model() for P's model.
MPPI_HD void step_lane(const ModelParams& P, const StepConstants& C, float* s, const float* u) {
  const int m = P.channels;
  const bool vs = P.velocity_states != 0;
  float v0 = vs ? s[kPoseDim] : 0.f, v1 = vs ? s[kPoseDim + 1] : 0.f, v2 = vs && m > 2 ? s[kPoseDim + 2] : 0.f;
  const float u2 = m > 2 ? u[2] : 0.f;
  switch (P.model * 2 + (vs ? 1 : 0)) {
    case kOmni * 2: step_model<kOmni, false>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kOmni * 2 + 1: step_model<kOmni, true>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kAckermann * 2: step_model<kAckermann, false>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kAckermann * 2 + 1: step_model<kAckermann, true>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kWheels * 2: step_model<kWheels, false>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kWheels * 2 + 1: step_model<kWheels, true>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    case kDiffDrive * 2 + 1: step_model<kDiffDrive, true>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
    default: step_model<kDiffDrive, false>(P, C, s[0], s[1], s[2], v0, v1, v2, u[0], u[1], u2); break;
  }
  if (vs) {
    s[kPoseDim] = v0;
    s[kPoseDim + 1] = v1;
    if (m > 2) s[kPoseDim + 2] = v2;
  }
}

/// The commands in flight (D = P.delay_steps of them, m values each, oldest
/// first: in_flight[k * m + j]) applied to s, one step each: the state at the
/// time the command computed now takes effect.
MPPI_HD void apply_in_flight(const ModelParams& P, const StepConstants& C, float* s, const float* in_flight) {
  for (int k = 0; k < P.delay_steps; ++k) step_lane(P, C, s, in_flight + k * P.channels);
}

/// The factor a speed limit [m/s] puts on the command bounds (Nav2's speed
/// limit scales every velocity bound alike): limit / the fastest forward
/// speed the bounds allow (hi[0]; kWheels: r/2 (hi[0] + hi[1])) when that is
/// positive and above the limit; 1 otherwise (and for no limit: 0 or NaN).
MPPI_HD float speed_factor(const ModelParams& P, float limit) {
  const float top = P.model == kWheels ? P.half_radius * (P.hi[0] + P.hi[1]) : P.hi[0];
  return (limit > 0.f && top > 0.f && limit < top) ? limit / top : 1.f;
}

/// The bounds of channel j under speed factor f: a velocity's scaled by f,
/// the Ackermann steering's (channel 1) as they are.
MPPI_HD void limited_bounds(const ModelParams& P, int j, float f, float* lo, float* hi) {
  const float s = (P.model == kAckermann && j == 1) ? 1.f : f;
  *lo = P.lo[j] * s;
  *hi = P.hi[j] * s;
}

/// Box projection of one command in place.
MPPI_HD void project(const ModelParams& P, float* u) {
  for (int j = 0; j < P.channels; ++j) u[j] = clampf(u[j], P.lo[j], P.hi[j]);
}

}  // namespace ground
}  // namespace mppi
