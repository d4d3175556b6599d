// The shared quadrotor model math (mppi/quadrotor/model.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mppi/quadrotor/model.hpp"

namespace q = mppi::quad;

namespace {
void matmul(const double* A, const double* B, double* C) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      C[3 * r + c] = 0;
      for (int k = 0; k < 3; ++k) C[3 * r + c] += A[3 * r + k] * B[3 * k + c];
    }
}
}  // namespace

TEST(QuadModel, RotationIsOrthonormalAndEqualsThePapersMatrix) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> a(-3.0, 3.0);
  for (int n = 0; n < 200; ++n) {
    const double ph = a(rng), th = a(rng), ps = a(rng);
    double R[9];
    q::rotation_zxy(ph, th, ps, R);
    // The paper's matrix, entry by entry.
    const double cph = std::cos(ph), sph = std::sin(ph), cth = std::cos(th), sth = std::sin(th),
                 cps = std::cos(ps), sps = std::sin(ps);
    const double P[9] = {cps * cth - sph * sps * sth, -cph * sps, cps * sth + cth * sph * sps,
                         cth * sps + cps * sph * sth, cph * cps,  sps * sth - cps * cth * sph,
                         -cph * sth,                  sph,        cph * cth};
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(R[i], P[i], 1e-14);
    // And it is Rz(psi) Rx(phi) Ry(theta).
    const double Rz[9] = {cps, -sps, 0, sps, cps, 0, 0, 0, 1};
    const double Rx[9] = {1, 0, 0, 0, cph, -sph, 0, sph, cph};
    const double Ry[9] = {cth, 0, sth, 0, 1, 0, -sth, 0, cth};
    double T1[9], T2[9];
    matmul(Rz, Rx, T1);
    matmul(T1, Ry, T2);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(R[i], T2[i], 1e-14);
    // R R' = I, det R = 1.
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        double s = 0;
        for (int k = 0; k < 3; ++k) s += R[3 * r + k] * R[3 * c + k];
        EXPECT_NEAR(s, r == c ? 1.0 : 0.0, 1e-14);
      }
    const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                       R[2] * (R[3] * R[7] - R[4] * R[6]);
    EXPECT_NEAR(det, 1.0, 1e-13);
  }
}

TEST(QuadModel, EulerAndQuaternionRoundTrips) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uph(-1.5, 1.5), ua(-3.1, 3.1);
  for (int n = 0; n < 500; ++n) {
    const double ph = uph(rng), th = ua(rng), ps = ua(rng);
    double R[9], quat[4], R2[9], quat2[4];
    q::rotation_zxy(ph, th, ps, R);
    double a, b, c;
    q::euler_zxy_from_rotation(R, &a, &b, &c);
    EXPECT_NEAR(a, ph, 1e-9);
    EXPECT_NEAR(b, th, 1e-9);
    EXPECT_NEAR(c, ps, 1e-9);
    q::quaternion_from_euler_zxy(ph, th, ps, quat);
    EXPECT_NEAR(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3], 1.0, 1e-12);
    q::rotation_from_quaternion(quat, R2);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(R[i], R2[i], 1e-12);
    q::quaternion_from_rotation(R, quat2);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(quat[i], quat2[i], 1e-9);
    q::euler_zxy_from_quaternion(quat, &a, &b, &c);
    EXPECT_NEAR(a, ph, 1e-9);
    EXPECT_NEAR(b, th, 1e-9);
    EXPECT_NEAR(c, ps, 1e-9);
  }
  // REFERENCE's formulas on a known case: a pure yaw of +90 deg (x_B points to world +y).
  const double qz[4] = {0, 0, std::sin(M_PI / 4), std::cos(M_PI / 4)};
  double a, b, c;
  q::euler_zxy_from_quaternion(qz, &a, &b, &c);
  EXPECT_NEAR(a, 0, 1e-12);
  EXPECT_NEAR(b, 0, 1e-12);
  EXPECT_NEAR(c, M_PI / 2, 1e-12);
  // A non-unit quaternion is normalised.
  const double qs[4] = {0, 0, 2 * std::sin(M_PI / 4), 2 * std::cos(M_PI / 4)};
  q::euler_zxy_from_quaternion(qs, &a, &b, &c);
  EXPECT_NEAR(c, M_PI / 2, 1e-12);
}

TEST(QuadModel, EulerRateMapInvertsT) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uph(-1.4, 1.4), u(-2, 2);
  for (int n = 0; n < 200; ++n) {
    const double ph = uph(rng), th = u(rng), p = u(rng), qq = u(rng), r = u(rng);
    double dph, dth, dps, p2, q2, r2;
    q::euler_rates_from_body_rates(ph, th, p, qq, r, &dph, &dth, &dps);
    // Omega = T Phi' with the paper's T.
    const double T[9] = {std::cos(th), 0, -std::cos(ph) * std::sin(th), 0, 1, std::sin(ph),
                         std::sin(th), 0, std::cos(ph) * std::cos(th)};
    EXPECT_NEAR(T[0] * dph + T[1] * dth + T[2] * dps, p, 1e-12);
    EXPECT_NEAR(T[3] * dph + T[4] * dth + T[5] * dps, qq, 1e-12);
    EXPECT_NEAR(T[6] * dph + T[7] * dth + T[8] * dps, r, 1e-12);
    q::body_rates_from_euler_rates(ph, th, dph, dth, dps, &p2, &q2, &r2);
    EXPECT_NEAR(p2, p, 1e-12);
    EXPECT_NEAR(q2, qq, 1e-12);
    EXPECT_NEAR(r2, r, 1e-12);
  }
}

TEST(QuadModel, AllocationRoundTripAndConventions) {
  const q::Params<double> P;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> w(0, 838);
  for (int n = 0; n < 200; ++n) {
    const double s[4] = {std::pow(w(rng), 2), std::pow(w(rng), 2), std::pow(w(rng), 2),
                         std::pow(w(rng), 2)};
    double u[4], s2[4];
    q::wrench_from_rotor_sq(P, s, u);
    q::rotor_sq_from_wrench(P, u, s2);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(s2[i], s[i], 1e-6 * (1 + s[i]));
  }
  // "+" layout: 1 front, 2 left, 3 back, 4 right; tau_z uses kF * kM.
  const double base = 400.0 * 400.0, d = 1000.0;
  double u[4];
  const double s2[4] = {base, base + d, base, base};  // left rotor faster -> roll +x
  q::wrench_from_rotor_sq(P, s2, u);
  EXPECT_NEAR(u[1], P.kF * P.arm_length * d, 1e-15);
  EXPECT_NEAR(u[2], 0, 1e-15);
  const double s3[4] = {base, base, base + d, base};  // back rotor faster -> pitch +y (nose down)
  q::wrench_from_rotor_sq(P, s3, u);
  EXPECT_NEAR(u[2], P.kF * P.arm_length * d, 1e-15);
  EXPECT_NEAR(u[1], 0, 1e-15);
  const double s13[4] = {base + d, base, base + d, base};
  q::wrench_from_rotor_sq(P, s13, u);
  EXPECT_NEAR(u[3], P.kF * P.kM * 2 * d, 1e-15);
  EXPECT_NEAR(u[0], P.kF * (4 * base + 2 * d), 1e-12);
}

TEST(QuadModel, ClampingInRotorSpace) {
  const q::Params<double> P;
  // A feasible command stays as it is.
  const double s[4] = {300.0 * 300, 500.0 * 500, 450.0 * 450, 600.0 * 600};
  double u[4], uc[4];
  q::wrench_from_rotor_sq(P, s, u);
  for (int i = 0; i < 4; ++i) uc[i] = u[i];
  q::clamp_wrench(P, uc);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(uc[i], u[i], 1e-9 * (1 + std::fabs(u[i])));
  // Infeasible ones land inside: every rotor within [wmin^2, wmax^2].
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> F(-10, 40), tau(-2, 2), tz(-0.5, 0.5);
  int changed = 0;
  for (int n = 0; n < 500; ++n) {
    double v[4] = {F(rng), tau(rng), tau(rng), tz(rng)}, v0[4];
    for (int i = 0; i < 4; ++i) v0[i] = v[i];
    q::clamp_wrench(P, v);
    double sq[4];
    q::rotor_sq_from_wrench(P, v, sq);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(sq[i], -1e-6);
      EXPECT_LE(sq[i], 838.0 * 838.0 * (1 + 1e-12));
    }
    bool diff = false;
    for (int i = 0; i < 4; ++i) diff |= std::fabs(v[i] - v0[i]) > 1e-9;
    changed += diff;
    // Idempotent.
    double w[4] = {v[0], v[1], v[2], v[3]};
    q::clamp_wrench(P, w);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(w[i], v[i], 1e-9 * (1 + std::fabs(v[i])));
  }
  EXPECT_GT(changed, 100);  // the samples really were infeasible
  // Rotor speeds of a command: hover -> four equal speeds of sqrt(m g / 4 kF).
  const double hover[4] = {P.hover_thrust(), 0, 0, 0};
  double wr[4];
  q::rotor_speeds_from_wrench(P, hover, wr);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(wr[i], 453.2, 0.1);
}

TEST(QuadModel, BoxHullContainsTheFeasibleSet) {
  const q::Params<double> P;
  double lo[4], hi[4];
  q::wrench_box(P, lo, hi);
  EXPECT_NEAR(hi[0], 4 * P.kF * 838.0 * 838.0, 1e-9);
  EXPECT_NEAR(lo[0], 0.0, 1e-12);
  EXPECT_NEAR(hi[1], P.kF * P.arm_length * 838.0 * 838.0, 1e-12);
  EXPECT_NEAR(hi[3], 2 * P.kF * P.kM * 838.0 * 838.0, 1e-12);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> w(0, 838);
  for (int n = 0; n < 200; ++n) {
    const double s[4] = {std::pow(w(rng), 2), std::pow(w(rng), 2), std::pow(w(rng), 2),
                         std::pow(w(rng), 2)};
    double u[4];
    q::wrench_from_rotor_sq(P, s, u);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GE(u[i], lo[i] - 1e-12);
      EXPECT_LE(u[i], hi[i] + 1e-12);
    }
  }
}

TEST(QuadModel, EnergyAtHoverIsAbout194W) {
  const q::Params<double> P;
  const double w = P.hover_rotor_speed();
  EXPECT_NEAR(w, 453.2, 0.1);
  const double ws[4] = {w, w, w, w};
  EXPECT_NEAR(q::total_power(ws), 194.4, 0.5);
  // The formula itself at one speed.
  EXPECT_NEAR(q::rotor_power(100.0), 2.13e-7 * 1e6 + 1.75e-4 * 1e4 - 1.87 + 1.314, 1e-12);
  EXPECT_DOUBLE_EQ(q::rotor_power(-100.0), q::rotor_power(100.0));
}

TEST(QuadModel, WrapAngle) {
  EXPECT_NEAR(q::wrap_angle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(q::wrap_angle(-M_PI), M_PI, 1e-12);  // (-pi, pi]
  EXPECT_NEAR(q::wrap_angle(0.5 - 4 * M_PI), 0.5, 1e-12);
  EXPECT_NEAR(q::wrap_angle(-0.5 + 6 * M_PI), -0.5, 1e-12);
  for (double a = -20; a < 20; a += 0.37) {
    const double w = q::wrap_angle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(a - w, 2 * M_PI), 0.0, 1e-9);
  }
  EXPECT_GT(q::wrap_angle(-3.14159265f), -3.14159265f);
}

TEST(QuadModel, Rk4MatchesFreeFallExactly) {
  const q::Params<double> P;
  double x[12] = {0, 0, 10, 0, 0, 0, 0, 0, 0, 0, 0, 0}, xn[12];
  const double u[4] = {0, 0, 0, 0};
  for (int i = 0; i < 50; ++i) {
    q::rk4_step(P, x, u, 0.02, xn);
    for (int j = 0; j < 12; ++j) x[j] = xn[j];
  }
  EXPECT_NEAR(x[2], 10 - 0.5 * 9.81 * 1.0, 1e-9);
  EXPECT_NEAR(x[8], -9.81, 1e-9);
}

TEST(QuadModel, FastSinCosIsAccurate) {
  float worst = 0.f;
  for (double a = -200.0; a < 200.0; a += 0.00377) {
    const float x = static_cast<float>(a);
    float s, c;
    q::fast_sincosf(x, &s, &c);
    worst = std::max(worst, static_cast<float>(std::fabs(s - std::sin(static_cast<double>(x)))));
    worst = std::max(worst, static_cast<float>(std::fabs(c - std::cos(static_cast<double>(x)))));
  }
  EXPECT_LT(worst, 2.5e-7f);
  float s, c;
  q::fast_sincosf(std::nanf(""), &s, &c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  q::fast_sincosf(1e30f, &s, &c);  // huge: bounded, no UB
  EXPECT_LE(std::fabs(s), 1.01f);
  EXPECT_LE(std::fabs(c), 1.01f);
}

TEST(QuadModel, WrapAngleFast) {
  for (double a = -1000.0; a < 1000.0; a += 0.00917) {
    const float x = static_cast<float>(a);
    const float w = q::wrap_angle_fast(x);
    ASSERT_LE(std::fabs(w), M_PI + 2e-4) << x;
    ASSERT_NEAR(std::remainder(static_cast<double>(x) - w, 2 * M_PI), 0.0, 2e-7) << x;
  }
  EXPECT_NEAR(q::wrap_angle_fast(static_cast<float>(2 * M_PI - 0.2)), -0.2f, 1e-6);
  EXPECT_TRUE(std::isnan(q::wrap_angle_fast(std::nanf(""))));
}
