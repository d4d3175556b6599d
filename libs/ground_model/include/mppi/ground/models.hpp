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

MPPI_HD float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

/// sin and cos of a, branch-free (vectorises over lanes with SSE2; the same
/// floats on the device). Reduction by pi/2 in three parts (Cody-Waite),
/// minimax polynomials on [-pi/4, pi/4]; absolute error below 1e-7 for
/// |a| < 1e4. Needs strict float semantics (no -ffast-math).
MPPI_HD void sincos(float a, float* s_out, float* c_out) {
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
MPPI_HD float reach(float v, float c, int lag, float alpha, float up, float down) {
  const float target = lag ? v + (c - v) * alpha : c;
  const float d = target - v;
  const float lo = v > 0.f ? -down : -up;
  const float hi = v < 0.f ? down : up;
  const float dc = clampf(d, lo, hi);
  return dc == d ? target : v + dc;
}

/// Pose rates (x', y', theta') of the model at heading th under velocities w
/// (the command, or the reached velocities).
MPPI_HD void pose_rates(const ModelParams& P, float th, const float* w, float* dx, float* dy, float* dth) {
  float s, c;
  sincos(th, &s, &c);
  if (P.model == kOmni) {
    *dx = w[0] * c - w[1] * s;
    *dy = w[0] * s + w[1] * c;
    *dth = w[2];
  } else if (P.model == kWheels) {
    const float v = P.half_radius * (w[0] + w[1]);
    *dx = v * c;
    *dy = v * s;
    *dth = P.radius_over_track * (w[0] - w[1]);
  } else {
    float kappa = w[1];  // kDiffDrive: wz; kAckermann curvature mode: kappa
    if (P.model == kAckermann) {
      if (P.steer_angle) {
        float ss, cs;
        sincos(w[1], &ss, &cs);  // |steering angle| < pi/2 (min_turning_radius): cs > 0
        kappa = ss / cs * P.inv_wheelbase;
      }
      kappa = w[0] * kappa;
    }
    *dx = w[0] * c;
    *dy = w[0] * s;
    *dth = kappa;
  }
}

/// One step of one lane: s = [x, y, theta, (reached velocities)] in place
/// under the command u (m values).
MPPI_HD void step_lane(const ModelParams& P, const StepConstants& C, float* s, const float* u) {
  float w[kMaxChannels] = {0.f, 0.f, 0.f};
  for (int j = 0; j < P.channels; ++j)
    w[j] = P.velocity_states ? reach(s[kPoseDim + j], u[j], C.lag, C.alpha, C.up[j], C.down[j]) : u[j];
  float dx, dy, dth;
  pose_rates(P, s[2], w, &dx, &dy, &dth);
  s[0] = s[0] + C.dt * dx;
  s[1] = s[1] + C.dt * dy;
  s[2] = s[2] + C.dt * dth;
  if (P.velocity_states)
    for (int j = 0; j < P.channels; ++j) s[kPoseDim + j] = w[j];
}

/// The commands in flight (D = P.delay_steps of them, m values each, oldest
/// first: in_flight[k * m + j]) applied to s, one step each: the state at the
/// time the command computed now takes effect.
MPPI_HD void apply_in_flight(const ModelParams& P, const StepConstants& C, float* s, const float* in_flight) {
  for (int k = 0; k < P.delay_steps; ++k) step_lane(P, C, s, in_flight + k * P.channels);
}

/// Box projection of one command in place.
MPPI_HD void project(const ModelParams& P, float* u) {
  for (int j = 0; j < P.channels; ++j) u[j] = clampf(u[j], P.lo[j], P.hi[j]);
}

}  // namespace ground
}  // namespace mppi
