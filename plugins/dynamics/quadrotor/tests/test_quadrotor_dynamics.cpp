// The `quadrotor` dynamics plugin: equilibria, free fall, torques, the
// vectorised batch step against the scalar model, projection and conversions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/quadrotor/model.hpp"
#include "quadrotor_dynamics.hpp"

using mppi::BatchView;
using mppi::plugins::QuadrotorDynamics;
namespace q = mppi::quad;

namespace {

struct Batch {
  int lanes, stride, dim;
  std::vector<float> data;
  Batch(int dim_, int lanes_, int stride_) : lanes(lanes_), stride(stride_), dim(dim_),
                                             data(static_cast<size_t>(dim_) * stride_, 0.f) {}
  BatchView<float> view() { return {data.data(), 1, dim, lanes, stride}; }
  BatchView<const float> cview() const { return {data.data(), 1, dim, lanes, stride}; }
  float& operator()(int i, int l) { return data[static_cast<size_t>(i) * stride + l]; }
};

// A plugin with its declared defaults applied, initialised.
struct Fixture {
  QuadrotorDynamics dyn;
  mppi::ParameterDeclarer decl;
  Fixture() {
    dyn.declare_parameters(decl);
    mppi::InitContext ctx;
    ctx.instance = "dynamics.quadrotor";
    std::string err;
    EXPECT_TRUE(dyn.init(ctx, &err)) << err;
  }
  // Integrates one lane's state n steps with constant control.
  void integrate(float* x, const float* u, int n, float dt = 0.02f) {
    Batch X(12, 1, 4), U(4, 1, 4), XN(12, 1, 4);
    for (int i = 0; i < 12; ++i) X(i, 0) = x[i];
    for (int j = 0; j < 4; ++j) U(j, 0) = u[j];
    for (int s = 0; s < n; ++s) {
      dyn.step(X.cview(), U.cview(), dt, XN.view());
      X.data = XN.data;
    }
    for (int i = 0; i < 12; ++i) x[i] = X(i, 0);
  }
};

}  // namespace

TEST(QuadDynamics, SpecsNameUnitsAndFrames) {
  Fixture f;
  ASSERT_EQ(f.dyn.nx(), 12);
  ASSERT_EQ(f.dyn.nu(), 4);
  const char* names[] = {"x", "y", "z", "phi", "theta", "psi", "vx", "vy", "vz", "p", "q", "r"};
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(f.dyn.state_spec().elements[i].name, names[i]);
    EXPECT_FALSE(f.dyn.state_spec().elements[i].unit.empty());
    EXPECT_FALSE(f.dyn.state_spec().elements[i].frame.empty());
  }
  EXPECT_EQ(f.dyn.control_spec().elements[0].name, "F");
  EXPECT_EQ(f.dyn.control_spec().elements[3].unit, "N m");
  const mppi::ParamSpec* km = f.decl.find("kM");
  ASSERT_NE(km, nullptr);
  EXPECT_EQ(km->unit, "m");
  ASSERT_NE(f.decl.find("integrator"), nullptr);
  EXPECT_EQ(f.decl.find("integrator")->choices.size(), 2u);
}

TEST(QuadDynamics, HoverIsAnEquilibrium) {
  for (const char* integ : {"euler", "rk4"}) {
    Fixture f;
    f.decl.find("integrator")->assign(mppi::ParamValue(std::string(integ)));
    std::string err;
    ASSERT_TRUE(f.dyn.init(mppi::InitContext{}, &err)) << err;
    ASSERT_EQ(f.dyn.rk4(), std::string(integ) == "rk4");
    float u[4];
    f.dyn.nominal_control(u);
    EXPECT_NEAR(u[0], 0.716f * 9.81f, 1e-5);
    EXPECT_EQ(u[1], 0.f);
    float x[12] = {3, -2, 1.5f, 0, 0, 1.2f, 0, 0, 0, 0, 0, 0};
    f.integrate(x, u, 250);
    const float x0[12] = {3, -2, 1.5f, 0, 0, 1.2f, 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(x[i], x0[i], 1e-4) << integ << " element " << i;
  }
}

TEST(QuadDynamics, FreeFall) {
  Fixture f;
  float x[12] = {0, 0, 20, 0, 0, 0.4f, 0, 0, 0, 0, 0, 0};
  const float u[4] = {0, 0, 0, 0};
  const int n = 50;
  const float dt = 0.02f;
  f.integrate(x, u, n, dt);
  // Explicit Euler: v_n = -g n dt, z_n = z0 - g dt^2 n (n - 1) / 2.
  EXPECT_NEAR(x[8], -9.81f * n * dt, 1e-4);
  EXPECT_NEAR(x[2], 20 - 9.81f * dt * dt * n * (n - 1) / 2, 1e-3);
  for (int i : {0, 1, 3, 4, 6, 7, 9, 10, 11}) EXPECT_NEAR(x[i], 0.f, 1e-6) << i;
  EXPECT_NEAR(x[5], 0.4f, 1e-6);
}

TEST(QuadDynamics, PureYawTorqueSpinsOnlyYaw) {
  Fixture f;
  float u[4];
  f.dyn.nominal_control(u);
  u[3] = 0.01f;  // N m
  float x[12] = {1, 2, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const int n = 100;
  f.integrate(x, u, n);
  const float t = n * 0.02f;
  EXPECT_NEAR(x[11], 0.01f / 0.012f * t, 1e-4);  // r = tau_z / Jzz * t
  EXPECT_GT(x[5], 0.5f);                          // psi grew
  // Euler: psi_n = sum_{k<n} r_k dt = (tau/J) dt^2 n (n-1) / 2
  EXPECT_NEAR(x[5], 0.01f / 0.012f * 0.02f * 0.02f * n * (n - 1) / 2, 1e-3);
  for (int i : {0, 1, 2, 3, 4, 6, 7, 8, 9, 10}) {
    const float x0[12] = {1, 2, 3, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    EXPECT_NEAR(x[i], x0[i], 1e-5) << "element " << i;
  }
}

TEST(QuadDynamics, RollTorqueTiltsThrustTowardMinusY) {
  Fixture f;
  float u[4];
  f.dyn.nominal_control(u);
  u[1] = 0.002f;  // +tau_x: positive roll (right side down in FLU) -> drifts to -y
  float x[12] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  f.integrate(x, u, 25);
  EXPECT_GT(x[9], 0.f);   // p
  EXPECT_GT(x[3], 0.f);   // phi
  EXPECT_LT(x[7], 0.f);   // vy
  EXPECT_NEAR(x[6], 0.f, 1e-6);
}

TEST(QuadDynamics, BatchStepMatchesScalarModel) {
  for (const char* integ : {"euler", "rk4"}) {
    Fixture f;
    f.decl.find("integrator")->assign(mppi::ParamValue(std::string(integ)));
    f.decl.find("mass")->assign(mppi::ParamValue(0.8));
    std::string err;
    ASSERT_TRUE(f.dyn.init(mppi::InitContext{}, &err)) << err;
    const int lanes = 141, stride = 160;  // not a multiple of the chunk or of 4
    Batch X(12, lanes, stride), U(4, lanes, stride), XN(12, lanes, stride);
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> pos(-20, 20), ang(-1.2f, 1.2f), yaw(-6, 6), vel(-3, 3),
        rate(-2, 2), F(0, 20), tau(-0.5f, 0.5f);
    for (int l = 0; l < lanes; ++l) {
      for (int i = 0; i < 3; ++i) X(i, l) = pos(rng);
      X(3, l) = ang(rng); X(4, l) = ang(rng); X(5, l) = yaw(rng);
      for (int i = 6; i < 9; ++i) X(i, l) = vel(rng);
      for (int i = 9; i < 12; ++i) X(i, l) = rate(rng);
      U(0, l) = F(rng);
      for (int j = 1; j < 4; ++j) U(j, l) = tau(rng) * (j == 3 ? 0.1f : 1.f);
    }
    // Padding lanes must stay untouched.
    for (int i = 0; i < 12; ++i)
      for (int l = lanes; l < stride; ++l) XN(i, l) = 123.f;
    f.dyn.step(X.cview(), U.cview(), 0.02f, XN.view());
    q::Params<float> P = f.dyn.params().cast<float>();
    EXPECT_FLOAT_EQ(P.mass, 0.8f);
    for (int l = 0; l < lanes; ++l) {
      float xs[12], us[4], xr[12];
      for (int i = 0; i < 12; ++i) xs[i] = X(i, l);
      for (int j = 0; j < 4; ++j) us[j] = U(j, l);
      if (std::string(integ) == "rk4") q::rk4_step(P, xs, us, 0.02f, xr);
      else q::euler_step(P, xs, us, 0.02f, xr);
      for (int i = 0; i < 12; ++i)
        EXPECT_NEAR(XN(i, l), xr[i], 2e-5f * (1.f + std::fabs(xr[i]))) << integ << " lane " << l << " i " << i;
    }
    for (int i = 0; i < 12; ++i)
      for (int l = lanes; l < stride; ++l) EXPECT_EQ(XN(i, l), 123.f);
  }
}

TEST(QuadDynamics, EulerStepIsFiniteAtTheAttitudeSingularity) {
  Fixture f;
  float u[4];
  f.dyn.nominal_control(u);
  float x[12] = {0, 0, 2, static_cast<float>(M_PI / 2), 0, 0, 0, 0, 0, 0.3f, 0.1f, 0.2f};
  f.integrate(x, u, 1);
  for (int i = 0; i < 12; ++i) EXPECT_TRUE(std::isfinite(x[i])) << i;
}

TEST(QuadDynamics, ProjectionClampsInRotorSpace) {
  Fixture f;
  const int lanes = 77, stride = 80, steps = 3;
  std::vector<float> buf(static_cast<size_t>(steps) * 4 * stride);
  BatchView<float> u{buf.data(), steps, 4, lanes, stride};
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> F(-5, 40), tau(-1.5f, 1.5f), tz(-0.3f, 0.3f);
  for (int t = 0; t < steps; ++t)
    for (int l = 0; l < lanes; ++l) {
      u(t, 0, l) = F(rng); u(t, 1, l) = tau(rng); u(t, 2, l) = tau(rng); u(t, 3, l) = tz(rng);
    }
  // Lane 0 of step 0 is feasible and must not move.
  const double s_ok[4] = {400.0 * 400, 420.0 * 420, 380.0 * 380, 500.0 * 500};
  double w_ok[4];
  q::wrench_from_rotor_sq(f.dyn.params(), s_ok, w_ok);
  for (int j = 0; j < 4; ++j) u(0, j, 0) = static_cast<float>(w_ok[j]);
  std::vector<float> before = buf;
  f.dyn.project_controls(u);
  const q::Params<double> P = f.dyn.params();
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(u(0, j, 0), w_ok[j], 1e-5 * (1 + std::fabs(w_ok[j])));
  int moved = 0;
  for (int t = 0; t < steps; ++t)
    for (int l = 0; l < lanes; ++l) {
      double v[4], s[4], ref[4];
      for (int j = 0; j < 4; ++j) {
        v[j] = u(t, j, l);
        ref[j] = before[(static_cast<size_t>(t) * 4 + j) * stride + l];
      }
      q::rotor_sq_from_wrench(P, v, s);
      for (int i = 0; i < 4; ++i) {
        EXPECT_GE(s[i], -1.0);  // float rounding on ~1e5..7e5 values
        EXPECT_LE(s[i], 838.0 * 838.0 + 1.0);
      }
      q::clamp_wrench(P, ref);
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(v[j], ref[j], 1e-4 * (1 + std::fabs(ref[j])));
      moved += std::fabs(v[0] - before[(static_cast<size_t>(t) * 4) * stride + l]) > 1e-3;
    }
  EXPECT_GT(moved, 20);
  float lo[4], hi[4];
  f.dyn.control_bounds(lo, hi);
  EXPECT_NEAR(hi[0], 4 * 8.54858e-6 * 838 * 838, 1e-3);
  EXPECT_EQ(lo[0], 0.f);
  EXPECT_LT(lo[1], 0.f);
}

TEST(QuadDynamics, NormalizeStateWrapsYawOnly) {
  Fixture f;
  float x[12] = {0, 0, 0, 0.2f, 0.1f, static_cast<float>(3 * M_PI - 0.5), 0, 0, 0, 0, 0, 0};
  f.dyn.normalize_state(x);
  EXPECT_NEAR(x[5], M_PI - 0.5, 1e-5);
  EXPECT_FLOAT_EQ(x[3], 0.2f);
}

TEST(QuadDynamics, OdometryConversionsEnuFlu) {
  Fixture f;
  // Yaw +90 deg: body forward (x_B) is world +y (north in ENU).
  mppi::OdometryData od;
  od.position = {1, 2, 3};
  od.orientation = {0, 0, std::sin(M_PI / 4), std::cos(M_PI / 4)};
  od.linear_velocity = {1.0, 0.0, 0.0};
  od.angular_velocity = {0.1, -0.2, 0.3};
  float x[12];
  std::string err;
  ASSERT_TRUE(f.dyn.state_from_odometry(od, x, &err)) << err;
  EXPECT_NEAR(x[0], 1, 1e-6); EXPECT_NEAR(x[1], 2, 1e-6); EXPECT_NEAR(x[2], 3, 1e-6);
  EXPECT_NEAR(x[5], M_PI / 2, 1e-6);
  EXPECT_NEAR(x[6], 0, 1e-6);
  EXPECT_NEAR(x[7], 1, 1e-6);
  EXPECT_NEAR(x[9], 0.1, 1e-6); EXPECT_NEAR(x[10], -0.2, 1e-6); EXPECT_NEAR(x[11], 0.3, 1e-6);

  // General round trip state -> odometry -> state.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> a(-1.3f, 1.3f), b(-3, 3);
  for (int n = 0; n < 100; ++n) {
    float xs[12] = {b(rng), b(rng), b(rng), a(rng), b(rng), b(rng), b(rng), b(rng), b(rng),
                    b(rng), b(rng), b(rng)};
    mppi::OdometryData o;
    ASSERT_TRUE(f.dyn.odometry_from_state(xs, &o, &err)) << err;
    // v_world = R v_body.
    double R[9];
    q::rotation_from_quaternion(o.orientation.data(), R);
    for (int r = 0; r < 3; ++r) {
      const double vw = R[3 * r] * o.linear_velocity[0] + R[3 * r + 1] * o.linear_velocity[1] +
                        R[3 * r + 2] * o.linear_velocity[2];
      EXPECT_NEAR(vw, xs[6 + r], 1e-5);
    }
    float back[12];
    ASSERT_TRUE(f.dyn.state_from_odometry(o, back, &err)) << err;
    for (int i = 0; i < 12; ++i) EXPECT_NEAR(back[i], xs[i], 2e-5) << i;
  }

  // Bad input: one-line errors, no crash.
  mppi::OdometryData bad = od;
  bad.position[1] = std::nan("");
  EXPECT_FALSE(f.dyn.state_from_odometry(bad, x, &err));
  EXPECT_NE(err.find("NaN"), std::string::npos);
  bad = od;
  bad.orientation = {0, 0, 0, 0};
  EXPECT_FALSE(f.dyn.state_from_odometry(bad, x, &err));
  EXPECT_NE(err.find("quaternion"), std::string::npos);
}

TEST(QuadDynamics, CommandsToActuatorsAndWrench) {
  Fixture f;
  float u[4];
  f.dyn.nominal_control(u);
  mppi::ActuatorsData act;
  std::string err;
  ASSERT_TRUE(f.dyn.command_to_actuators(u, &act, &err)) << err;
  ASSERT_EQ(act.velocity.size(), 4u);
  ASSERT_EQ(act.normalized.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(act.velocity[i], 453.2, 0.1);
    EXPECT_NEAR(act.normalized[i], 453.2 / 838.0, 1e-3);
  }
  // +tau_x: the left rotor (2) faster than the right one (4); +tau_z: 1 and 3 faster.
  u[1] = 0.05f;
  u[3] = 0.001f;
  ASSERT_TRUE(f.dyn.command_to_actuators(u, &act, &err));
  EXPECT_GT(act.velocity[1], act.velocity[3]);
  EXPECT_GT(act.velocity[0] + act.velocity[2], act.velocity[1] + act.velocity[3] - 1e-9);
  EXPECT_NEAR(act.velocity[0], act.velocity[2], 1e-9);
  // An infeasible command is clamped to the rotor limits.
  const float big[4] = {100.f, 0, 0, 0};
  ASSERT_TRUE(f.dyn.command_to_actuators(big, &act, &err));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(act.velocity[i], 838.0, 1e-9);
  mppi::WrenchData wr;
  ASSERT_TRUE(f.dyn.command_to_wrench(u, &wr, &err));
  EXPECT_NEAR(wr.force[2], u[0], 1e-6);
  EXPECT_EQ(wr.force[0], 0.0);
  EXPECT_NEAR(wr.torque[0], 0.05, 1e-7);
  EXPECT_NEAR(wr.torque[2], 0.001, 1e-7);
  const float nan_u[4] = {std::nanf(""), 0, 0, 0};
  EXPECT_FALSE(f.dyn.command_to_actuators(nan_u, &act, &err));
  EXPECT_FALSE(f.dyn.command_to_wrench(nan_u, &wr, &err));
}

TEST(QuadDynamics, RejectsInconsistentParameters) {
  {
    Fixture f;
    f.decl.find("min_rotor_speed")->assign(mppi::ParamValue(900.0));
    std::string err;
    mppi::InitContext ctx;
    ctx.instance = "dyn";
    EXPECT_FALSE(f.dyn.init(ctx, &err));
    EXPECT_NE(err.find("min_rotor_speed"), std::string::npos) << err;
  }
  {
    Fixture f;
    f.decl.find("mass")->assign(mppi::ParamValue(5.0));  // cannot hover at 838 rad/s
    std::string err;
    EXPECT_FALSE(f.dyn.init(mppi::InitContext{}, &err));
    EXPECT_NE(err.find("hover"), std::string::npos) << err;
  }
  // Declared ranges reject a non-positive mass before init.
  Fixture f;
  std::string why;
  EXPECT_FALSE(f.decl.find("mass")->IsValid(mppi::ParamValue(0.0), &why));
  EXPECT_FALSE(f.decl.find("inertia")->IsValid(mppi::ParamValue(std::vector<double>{1, 2}), &why));
}

// ---- external-force observer ----------------------------------------------------

namespace {
// A plant: the model itself plus a constant external acceleration a (world
// frame), stepped at 500 Hz; the observer sees its state at 50 Hz.
struct ObserverRig {
  Fixture f;
  q::Params<double> P;
  ObserverRig(bool on, double tau = 0.5) {
    f.decl.find("disturbance_observer")->assign(mppi::ParamValue(on));
    f.decl.find("disturbance_time_constant")->assign(mppi::ParamValue(tau));
    std::string err;
    EXPECT_TRUE(f.dyn.init(mppi::InitContext{}, &err)) << err;
    P = f.dyn.params();
  }
  // Flies `seconds` under the hover command with a constant disturbance.
  void fly(double seconds, const double* a, double* x, double* t) {
    double u[4];
    float uf[4];
    f.dyn.nominal_control(uf);
    for (int j = 0; j < 4; ++j) u[j] = uf[j];
    const int cycles = static_cast<int>(seconds * 50.0 + 0.5);
    for (int c = 0; c < cycles; ++c) {
      float xf[12];
      for (int i = 0; i < 12; ++i) xf[i] = static_cast<float>(x[i]);
      f.dyn.observe(xf, *t, uf);
      for (int s = 0; s < 10; ++s) {
        double dx[12];
        q::state_derivative(P, x, u, dx);
        for (int i = 0; i < 12; ++i) x[i] += 0.002 * dx[i];
        for (int k = 0; k < 3; ++k) {
          x[q::kX + k] += 0.5 * a[k] * 0.002 * 0.002;  // exact for the added constant
          x[q::kVx + k] += a[k] * 0.002;
        }
      }
      *t += 0.02;
    }
  }
};
}  // namespace

TEST(QuadDynamics, ObserverConvergesToAConstantExternalAcceleration) {
  ObserverRig r(true, 0.5);
  double x[12] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0}, t = 0.0;
  const double a[3] = {1.4, -0.6, -0.9};  // e.g. a 1 N wind on 0.716 kg and a heavier vehicle
  r.fly(5.0, a, x, &t);  // 10 time constants
  const float* e = r.f.dyn.disturbance();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(e[k], a[k], 0.02 * std::fabs(a[k]) + 1e-3) << "axis " << k;
}

TEST(QuadDynamics, ObserverEstimateEntersTheStepAndResets) {
  ObserverRig r(true);
  const double a[3] = {0.5, 0.25, -1.0};
  r.f.dyn.set_disturbance(a);
  for (const char* integ : {"euler", "rk4"}) {
    r.f.decl.find("integrator")->assign(mppi::ParamValue(std::string(integ)));
    std::string err;
    ASSERT_TRUE(r.f.dyn.init(mppi::InitContext{}, &err)) << err;
    r.f.dyn.set_disturbance(a);
    float x[12] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0}, u[4];
    r.f.dyn.nominal_control(u);
    r.f.integrate(x, u, 50);  // 1 s at hover: only the external acceleration moves it
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(x[q::kVx + k], a[k] * 1.0, 1e-4) << integ << " axis " << k;
      const double p_exact = 0.5 * a[k];  // Euler lags by a[k] dt / 2 per second
      EXPECT_NEAR(x[q::kX + k] - (k == 2 ? 2.0 : 0.0), p_exact, std::string(integ) == "rk4" ? 1e-4 : 0.011)
          << integ << " axis " << k;
    }
  }
  r.f.dyn.reset_observer();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(r.f.dyn.disturbance()[k], 0.f);
}

TEST(QuadDynamics, ObserverOffKeepsThePaperModel) {
  ObserverRig r(false);
  double x[12] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0}, t = 0.0;
  const double a[3] = {1.0, 1.0, 1.0};
  r.fly(2.0, a, x, &t);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(r.f.dyn.disturbance()[k], 0.f);
}

TEST(QuadDynamics, ObserverIgnoresGapsAndNonFiniteStates) {
  ObserverRig r(true, 0.5);
  float x[12] = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0}, u[4];
  r.f.dyn.nominal_control(u);
  r.f.dyn.observe(x, 0.0, u);
  x[q::kVx] = 5.f;  // a jump after a 1 s gap (a state dropout) is not a disturbance
  r.f.dyn.observe(x, 1.0, u);
  EXPECT_EQ(r.f.dyn.disturbance()[0], 0.f);
  x[q::kVx] = std::nanf("");
  r.f.dyn.observe(x, 1.02, u);
  EXPECT_EQ(r.f.dyn.disturbance()[0], 0.f);
  EXPECT_TRUE(std::isfinite(r.f.dyn.disturbance()[1]));
}

TEST(QuadDynamics, ObserverParametersOutOfRangeAreOneLineErrorsAtTheirPosition) {
  const char* text =
      "dynamics:\n  plugin: quadrotor\n  params: {disturbance_observer: true, disturbance_time_constant: 0}\n"
      "costs: [{plugin: c}]\n";
  const mppi::PipelineConfig c = mppi::parse_pipeline(text, "q.yaml");
  QuadrotorDynamics dyn;
  mppi::ParameterDeclarer decl;
  dyn.declare_parameters(decl);
  try {
    mppi::apply_parameters(c.dynamics, decl);
    FAIL() << "disturbance_time_constant 0 was accepted";
  } catch (const mppi::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind("q.yaml:3:", 0), 0u) << what;
    EXPECT_NE(what.find("disturbance_time_constant"), std::string::npos) << what;
  }
  const mppi::PipelineConfig bad_type = mppi::parse_pipeline(
      "dynamics: {plugin: quadrotor, params: {disturbance_observer: maybe}}\ncosts: [{plugin: c}]\n", "q.yaml");
  QuadrotorDynamics dyn2;
  mppi::ParameterDeclarer decl2;
  dyn2.declare_parameters(decl2);
  EXPECT_THROW(mppi::apply_parameters(bad_type.dynamics, decl2), mppi::ConfigError);
}
