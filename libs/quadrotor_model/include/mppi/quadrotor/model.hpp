// mppi/quadrotor/model.hpp - the quadrotor model math, header-only.
//
// Shared by the `quadrotor` dynamics plugin (the prediction model), the
// `quadrotor_navigation` cost, the simulator (the true plant) and the CUDA
// kernels. Everything is a template on the scalar (float or double) and is
// marked MPPI_HD so that a .cu file can call it on the device.
//
// Conventions (those of the paper and its BOARR simulator):
//  * State x = [x y z phi theta psi vx vy vz p q r]: world ENU position and
//    velocity, ZXY Euler angles (roll phi about x_B, pitch theta about y_B,
//    yaw psi about z_B), body angular rates.
//  * R = Rz(psi) Rx(phi) Ry(theta) maps body to world (row-major R[3*r+c]):
//      [ cps cth - sph sps sth,  -cph sps,  cps sth + cth sph sps ]
//      [ cth sps + cps sph sth,   cph cps,  sps sth - cps cth sph ]
//      [ -cph sth,                sph,      cph cth               ]
//    Inverse: phi = asin(R32), theta = atan2(-R31, R33), psi = atan2(-R12, R22).
//  * Euler rates -> body rates: Omega = T Phi',
//      T = [[cth, 0, -cph sth], [0, 1, sph], [sth, 0, cph cth]].
//  * Control u = [F, tau_x, tau_y, tau_z] (body frame). "+" layout: rotor 1
//    front (+x), 2 left (+y), 3 back (-x), 4 right (-y); rotors 1 and 3 spin
//    so that their reaction torque is +z. With s_i = w_i^2:
//      F     = kF (s1 + s2 + s3 + s4)
//      tau_x = kF L (s2 - s4)
//      tau_y = kF L (s3 - s1)
//      tau_z = kF kM (s1 - s2 + s3 - s4)   (kM in metres: M_i = kM F_i)
//  * Power of one rotor (BOARR): 2.13e-7 |w|^3 + 1.75e-4 w^2 - 0.0187 |w| + 1.314 W.
#pragma once

#include <cmath>

// Same definition as mppi/philox.hpp (identical redefinitions are legal), so
// the two headers can be included in either order. MPPI_HD implies inline.
#ifndef MPPI_HD
#if defined(__CUDACC__)
#define MPPI_HD __host__ __device__ __forceinline__
#else
#define MPPI_HD inline
#endif
#endif

namespace mppi {
namespace quad {

/// Indices into the 12-element state and the 4-element control.
enum StateIndex : int {
  kX = 0, kY, kZ, kPhi, kTheta, kPsi, kVx, kVy, kVz, kP, kQ, kR, kStateDim
};
enum ControlIndex : int { kF = 0, kTauX, kTauY, kTauZ, kControlDim };

/// Physical parameters of the vehicle (defaults: RotorS "hummingbird").
template <class T>
struct Params {
  T mass = T(0.716);            ///< [kg]
  T Jxx = T(0.007), Jyy = T(0.007), Jzz = T(0.012);  ///< [kg m^2], body frame
  T arm_length = T(0.17);       ///< L, centre to rotor axis [m]
  T kF = T(8.54858e-6);         ///< thrust constant [N/(rad/s)^2]
  T kM = T(0.016);              ///< moment constant [m] (M_i = kM F_i)
  T min_rotor_speed = T(0);     ///< [rad/s]
  T max_rotor_speed = T(838);   ///< [rad/s]
  T gravity = T(9.81);          ///< [m/s^2]

  template <class U>
  MPPI_HD Params<U> cast() const {
    Params<U> p;
    p.mass = U(mass); p.Jxx = U(Jxx); p.Jyy = U(Jyy); p.Jzz = U(Jzz);
    p.arm_length = U(arm_length); p.kF = U(kF); p.kM = U(kM);
    p.min_rotor_speed = U(min_rotor_speed); p.max_rotor_speed = U(max_rotor_speed);
    p.gravity = U(gravity);
    return p;
  }
  MPPI_HD T hover_thrust() const { return mass * gravity; }
  MPPI_HD T hover_rotor_speed() const { return std::sqrt(hover_thrust() / (T(4) * kF)); }
};

namespace detail {
template <class T> MPPI_HD T clampv(T v, T lo, T hi) { return v < lo ? lo : (v > hi ? hi : v); }
template <class T> MPPI_HD T pi() { return T(3.14159265358979323846); }
}  // namespace detail

/// Wrap an angle to (-pi, pi].
template <class T>
MPPI_HD T wrap_angle(T a) {
  const T two_pi = T(2) * detail::pi<T>();
  a = a - two_pi * std::floor((a + detail::pi<T>()) / two_pi);  // [-pi, pi)
  if (a <= -detail::pi<T>()) a += two_pi;                       // (-pi, pi]
  return a;
}

/// sin and cos of a float at once, branch-free so that a loop over lanes
/// vectorises with plain SSE2 (GCC 12 leaves std::sin loops scalar without
/// -ffast-math, and Eigen's packet sin/cos is not inlined at -O2/-O3).
/// Cody-Waite reduction by pi/2 and minimax polynomials (Cephes sinf/cosf
/// coefficients); absolute error below 1e-7 for |x| < 1e4 (tested), bounded
/// (but meaningless) for huge |x|. Rounding to the nearest quadrant uses the 1.5 * 2^23 trick, which
/// needs strict float semantics (no -ffast-math / -fassociative-math).
MPPI_HD void fast_sincosf(float x, float* s_out, float* c_out) {
  const float kTwoOverPi = 0.636619772367581343f;
  const float kRound = 12582912.0f;  // 1.5 * 2^23
  float y = x * kTwoOverPi;
  y = y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y);
  y = y == y ? y : 0.f;  // NaN: keep the int conversion defined (the result stays NaN via r)
  const float j = (y + kRound) - kRound;  // nearest integer
  const int q = static_cast<int>(j);
  float r = x - j * 1.5703125f;
  r = r - j * 4.8375129699707031e-4f;
  r = r - j * 7.5497899548918821e-8f;
  // |r| <= pi/4 for |x| < ~6e6; beyond, the clamp keeps the result in about [-1, 1].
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

/// Angle reduced to about [-pi, pi] without a division or floor (vectorises
/// with SSE2): a - 2 pi round(a / 2 pi), rounding by the 1.5 * 2^23 trick and
/// a two-part 2 pi. Near +-pi either end may come out (|result| may exceed pi
/// by the float rounding of a / 2 pi, ~1e-4 at |a| = 1000); use it where only
/// the magnitude or the square matters (cost terms), wrap_angle() elsewhere.
/// Needs strict float semantics (no -ffast-math).
MPPI_HD float wrap_angle_fast(float a) {
  const float kRound = 12582912.0f;  // 1.5 * 2^23
  float y = a * 0.159154943091895336f;  // 1 / (2 pi)
  y = y > 4.0e6f ? 4.0e6f : (y < -4.0e6f ? -4.0e6f : y);
  const float j = (y + kRound) - kRound;
  const float r = a - j * 6.28125f;
  return r - j * 1.93530717958e-3f;  // 2 pi - 6.28125
}

// ---- rotations -------------------------------------------------------------

/// Body-to-world rotation for ZXY Euler angles, row-major R[3*row + col].
template <class T>
MPPI_HD void rotation_zxy(T phi, T theta, T psi, T* R) {
  const T cph = std::cos(phi), sph = std::sin(phi);
  const T cth = std::cos(theta), sth = std::sin(theta);
  const T cps = std::cos(psi), sps = std::sin(psi);
  R[0] = cps * cth - sph * sps * sth; R[1] = -cph * sps; R[2] = cps * sth + cth * sph * sps;
  R[3] = cth * sps + cps * sph * sth; R[4] = cph * cps;  R[5] = sps * sth - cps * cth * sph;
  R[6] = -cph * sth;                  R[7] = sph;        R[8] = cph * cth;
}

/// ZXY Euler angles of a rotation matrix (row-major). phi in [-pi/2, pi/2].
template <class T>
MPPI_HD void euler_zxy_from_rotation(const T* R, T* phi, T* theta, T* psi) {
  *phi = std::asin(detail::clampv(R[7], T(-1), T(1)));
  *theta = std::atan2(-R[6], R[8]);
  *psi = std::atan2(-R[1], R[4]);
}

/// Rotation matrix (row-major) of a unit quaternion (x, y, z, w); the
/// quaternion is normalised first (a zero quaternion gives the identity).
template <class T>
MPPI_HD void rotation_from_quaternion(const T* q, T* R) {
  T x = q[0], y = q[1], z = q[2], w = q[3];
  const T n = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(n > T(0))) { x = y = z = T(0); w = T(1); }
  else { x /= n; y /= n; z /= n; w /= n; }
  R[0] = T(1) - T(2) * (y * y + z * z); R[1] = T(2) * (x * y - z * w);         R[2] = T(2) * (x * z + y * w);
  R[3] = T(2) * (x * y + z * w);         R[4] = T(1) - T(2) * (x * x + z * z); R[5] = T(2) * (y * z - x * w);
  R[6] = T(2) * (x * z - y * w);         R[7] = T(2) * (y * z + x * w);         R[8] = T(1) - T(2) * (x * x + y * y);
}

/// Unit quaternion (x, y, z, w) with w >= 0 of a rotation matrix (Shepperd).
template <class T>
MPPI_HD void quaternion_from_rotation(const T* R, T* q) {
  const T tr = R[0] + R[4] + R[8];
  T x, y, z, w;
  if (tr > R[0] && tr > R[4] && tr > R[8]) {
    const T s = std::sqrt(tr + T(1)) * T(2);  // 4w
    w = T(0.25) * s; x = (R[7] - R[5]) / s; y = (R[2] - R[6]) / s; z = (R[3] - R[1]) / s;
  } else if (R[0] > R[4] && R[0] > R[8]) {
    const T s = std::sqrt(T(1) + R[0] - R[4] - R[8]) * T(2);  // 4x
    w = (R[7] - R[5]) / s; x = T(0.25) * s; y = (R[1] + R[3]) / s; z = (R[2] + R[6]) / s;
  } else if (R[4] > R[8]) {
    const T s = std::sqrt(T(1) + R[4] - R[0] - R[8]) * T(2);  // 4y
    w = (R[2] - R[6]) / s; x = (R[1] + R[3]) / s; y = T(0.25) * s; z = (R[5] + R[7]) / s;
  } else {
    const T s = std::sqrt(T(1) + R[8] - R[0] - R[4]) * T(2);  // 4z
    w = (R[3] - R[1]) / s; x = (R[2] + R[6]) / s; y = (R[5] + R[7]) / s; z = T(0.25) * s;
  }
  if (w < T(0)) { x = -x; y = -y; z = -z; w = -w; }
  const T n = std::sqrt(x * x + y * y + z * z + w * w);
  q[0] = x / n; q[1] = y / n; q[2] = z / n; q[3] = w / n;
}

/// Quaternion (x, y, z, w) of ZXY Euler angles: q = qz(psi) * qx(phi) * qy(theta).
template <class T>
MPPI_HD void quaternion_from_euler_zxy(T phi, T theta, T psi, T* q) {
  const T cx = std::cos(phi * T(0.5)), sx = std::sin(phi * T(0.5));
  const T cy = std::cos(theta * T(0.5)), sy = std::sin(theta * T(0.5));
  const T cz = std::cos(psi * T(0.5)), sz = std::sin(psi * T(0.5));
  // qz * qx = (cz sx, sz sx, sz cx, cz cx) as (x, y, z, w)
  const T ax = cz * sx, ay = sz * sx, az = sz * cx, aw = cz * cx;
  // (qz qx) * qy with qy = (0, sy, 0, cy)
  T x = aw * T(0) + ax * cy + ay * T(0) - az * sy;
  T y = aw * sy - ax * T(0) + ay * cy + az * T(0);
  T z = aw * T(0) + ax * sy - ay * T(0) + az * cy;
  T w = aw * cy - ax * T(0) - ay * sy - az * T(0);
  if (w < T(0)) { x = -x; y = -y; z = -z; w = -w; }
  q[0] = x; q[1] = y; q[2] = z; q[3] = w;
}

/// ZXY Euler angles of a quaternion (x, y, z, w), via the rotation matrix.
template <class T>
MPPI_HD void euler_zxy_from_quaternion(const T* q, T* phi, T* theta, T* psi) {
  T R[9];
  rotation_from_quaternion(q, R);
  euler_zxy_from_rotation(R, phi, theta, psi);
}

/// Euler rates from body rates: Phi' = T^-1 Omega. Singular at |phi| = pi/2.
template <class T>
MPPI_HD void euler_rates_from_body_rates(T phi, T theta, T p, T q, T r, T* dphi, T* dtheta,
                                                T* dpsi) {
  const T cph = std::cos(phi), sph = std::sin(phi);
  const T cth = std::cos(theta), sth = std::sin(theta);
  *dphi = cth * p + sth * r;
  *dpsi = (-sth * p + cth * r) / cph;
  *dtheta = q - sph * *dpsi;
}

/// Body rates from Euler rates: Omega = T Phi'.
template <class T>
MPPI_HD void body_rates_from_euler_rates(T phi, T theta, T dphi, T dtheta, T dpsi, T* p, T* q,
                                                T* r) {
  const T cph = std::cos(phi), sph = std::sin(phi);
  const T cth = std::cos(theta), sth = std::sin(theta);
  *p = cth * dphi - cph * sth * dpsi;
  *q = dtheta + sph * dpsi;
  *r = sth * dphi + cph * cth * dpsi;
}

// ---- allocation ------------------------------------------------------------

/// (F, tau) from squared rotor speeds s[i] = w_i^2 (rotor order 1..4 = front, left, back, right).
template <class T>
MPPI_HD void wrench_from_rotor_sq(const Params<T>& P, const T* s, T* u) {
  u[kF] = P.kF * (s[0] + s[1] + s[2] + s[3]);
  u[kTauX] = P.kF * P.arm_length * (s[1] - s[3]);
  u[kTauY] = P.kF * P.arm_length * (s[2] - s[0]);
  u[kTauZ] = P.kF * P.kM * (s[0] - s[1] + s[2] - s[3]);
}

/// Squared rotor speeds from (F, tau): the exact inverse of wrench_from_rotor_sq
/// (entries may be negative or above max^2 when the wrench is infeasible).
template <class T>
MPPI_HD void rotor_sq_from_wrench(const Params<T>& P, const T* u, T* s) {
  const T a = u[kF] / P.kF;
  const T b = u[kTauX] / (P.kF * P.arm_length);
  const T c = u[kTauY] / (P.kF * P.arm_length);
  const T d = u[kTauZ] / (P.kF * P.kM);
  const T s13 = T(0.5) * (a + d), s24 = T(0.5) * (a - d);
  s[0] = T(0.5) * (s13 - c);
  s[2] = T(0.5) * (s13 + c);
  s[1] = T(0.5) * (s24 + b);
  s[3] = T(0.5) * (s24 - b);
}

/// Rotor speeds [rad/s] of a wrench after clamping each w_i^2 to [wmin^2, wmax^2].
template <class T>
MPPI_HD void rotor_speeds_from_wrench(const Params<T>& P, const T* u, T* w) {
  T s[4];
  rotor_sq_from_wrench(P, u, s);
  const T lo = P.min_rotor_speed * P.min_rotor_speed, hi = P.max_rotor_speed * P.max_rotor_speed;
  for (int i = 0; i < 4; ++i) w[i] = std::sqrt(detail::clampv(s[i], lo, hi));
}

/// Project a wrench onto the feasible set in rotor-speed space, in place:
/// F,tau -> w^2 (inverse allocation), clamp each w_i^2 to [wmin^2, wmax^2],
/// back to F,tau. Feasible wrenches are unchanged (up to rounding).
template <class T>
MPPI_HD void clamp_wrench(const Params<T>& P, T* u) {
  T s[4];
  rotor_sq_from_wrench(P, u, s);
  const T lo = P.min_rotor_speed * P.min_rotor_speed, hi = P.max_rotor_speed * P.max_rotor_speed;
  for (int i = 0; i < 4; ++i) s[i] = detail::clampv(s[i], lo, hi);
  wrench_from_rotor_sq(P, s, u);
}

/// Box hull of the feasible (F, tau) set: lo[4], hi[4].
template <class T>
MPPI_HD void wrench_box(const Params<T>& P, T* lo, T* hi) {
  const T smin = P.min_rotor_speed * P.min_rotor_speed, smax = P.max_rotor_speed * P.max_rotor_speed;
  const T ds = smax - smin;
  lo[kF] = T(4) * P.kF * smin;                 hi[kF] = T(4) * P.kF * smax;
  lo[kTauX] = -P.kF * P.arm_length * ds;       hi[kTauX] = P.kF * P.arm_length * ds;
  lo[kTauY] = -P.kF * P.arm_length * ds;       hi[kTauY] = P.kF * P.arm_length * ds;
  lo[kTauZ] = -T(2) * P.kF * P.kM * ds;        hi[kTauZ] = T(2) * P.kF * P.kM * ds;
}

// ---- dynamics --------------------------------------------------------------

/// Continuous-time derivative dx = f(x, u) of the paper's model:
///   xi' = v;  m v' = -m g e3 + R F e3;  Phi' = T^-1 Omega;  J Omega' = Gamma - Omega x J Omega.
/// `ext_force` (world frame, N) is an optional extra force (wind) or null.
template <class T>
MPPI_HD void state_derivative(const Params<T>& P, const T* x, const T* u, T* dx,
                                     const T* ext_force = nullptr) {
  const T phi = x[kPhi], theta = x[kTheta], psi = x[kPsi];
  const T cph = std::cos(phi), sph = std::sin(phi);
  const T cth = std::cos(theta), sth = std::sin(theta);
  const T cps = std::cos(psi), sps = std::sin(psi);
  const T p = x[kP], q = x[kQ], r = x[kR];
  const T am = u[kF] / P.mass;
  dx[kX] = x[kVx];
  dx[kY] = x[kVy];
  dx[kZ] = x[kVz];
  // Euler rates (T^-1 Omega)
  const T dpsi = (-sth * p + cth * r) / cph;
  dx[kPhi] = cth * p + sth * r;
  dx[kTheta] = q - sph * dpsi;
  dx[kPsi] = dpsi;
  // Third column of R times F/m, minus gravity.
  dx[kVx] = am * (cps * sth + cth * sph * sps);
  dx[kVy] = am * (sps * sth - cps * cth * sph);
  dx[kVz] = am * (cph * cth) - P.gravity;
  if (ext_force) {
    dx[kVx] += ext_force[0] / P.mass;
    dx[kVy] += ext_force[1] / P.mass;
    dx[kVz] += ext_force[2] / P.mass;
  }
  // Euler's rotation equations, diagonal J.
  dx[kP] = (u[kTauX] + (P.Jyy - P.Jzz) * q * r) / P.Jxx;
  dx[kQ] = (u[kTauY] + (P.Jzz - P.Jxx) * r * p) / P.Jyy;
  dx[kR] = (u[kTauZ] + (P.Jxx - P.Jyy) * p * q) / P.Jzz;
}

/// One explicit Euler step (the paper's Algorithm 1, line 9).
template <class T>
MPPI_HD void euler_step(const Params<T>& P, const T* x, const T* u, T dt, T* x_next,
                               const T* ext_force = nullptr) {
  T dx[kStateDim];
  state_derivative(P, x, u, dx, ext_force);
  for (int i = 0; i < kStateDim; ++i) x_next[i] = x[i] + dt * dx[i];
}

/// One classical Runge-Kutta 4 step (u held constant over the step).
template <class T>
MPPI_HD void rk4_step(const Params<T>& P, const T* x, const T* u, T dt, T* x_next,
                             const T* ext_force = nullptr) {
  T k1[kStateDim], k2[kStateDim], k3[kStateDim], k4[kStateDim], xt[kStateDim];
  state_derivative(P, x, u, k1, ext_force);
  for (int i = 0; i < kStateDim; ++i) xt[i] = x[i] + T(0.5) * dt * k1[i];
  state_derivative(P, xt, u, k2, ext_force);
  for (int i = 0; i < kStateDim; ++i) xt[i] = x[i] + T(0.5) * dt * k2[i];
  state_derivative(P, xt, u, k3, ext_force);
  for (int i = 0; i < kStateDim; ++i) xt[i] = x[i] + dt * k3[i];
  state_derivative(P, xt, u, k4, ext_force);
  for (int i = 0; i < kStateDim; ++i)
    x_next[i] = x[i] + dt / T(6) * (k1[i] + T(2) * k2[i] + T(2) * k3[i] + k4[i]);
}

// ---- energy (BOARR) --------------------------------------------------------

/// Electrical power of one rotor at speed w [rad/s], in W.
template <class T>
MPPI_HD T rotor_power(T w) {
  const T a = std::fabs(w);
  return T(2.13e-7) * a * a * a + T(1.75e-4) * a * a - T(0.0187) * a + T(1.314);
}

/// Total power of the four rotors [W] (about 194 W at the hummingbird's hover).
template <class T>
MPPI_HD T total_power(const T* w) {
  return rotor_power(w[0]) + rotor_power(w[1]) + rotor_power(w[2]) + rotor_power(w[3]);
}

}  // namespace quad
}  // namespace mppi
