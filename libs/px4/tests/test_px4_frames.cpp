// PX4 frame conversions against hand-computed cases and round trips; the
// vehicle limits and normalised setpoints of the quadrotor (hummingbird).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "mppi/config.hpp"
#include "mppi/px4/frames.hpp"
#include "mppi/px4/setpoints.hpp"
#include "mppi/quadrotor/model.hpp"
#include "quadrotor_dynamics.hpp"

using namespace mppi;
using namespace mppi::px4;

namespace {
const double kS = std::sqrt(0.5);
const double kDeg = M_PI / 180.0;

// Same rotation (q and -q are the same attitude).
void expect_quat(const std::array<double, 4>& a, const std::array<double, 4>& b, double tol = 1e-6) {
  const double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  EXPECT_NEAR(std::fabs(dot), 1.0, tol) << "(" << a[0] << ", " << a[1] << ", " << a[2] << ", " << a[3] << ") vs ("
                                        << b[0] << ", " << b[1] << ", " << b[2] << ", " << b[3] << ")";
}
void expect_vec(const Vec3& a, const Vec3& b, double tol = 1e-6) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << "component " << i;
}
QuatWxyz px4_q(double yaw, double roll_about_x = 0.0, double pitch_about_y = 0.0) {
  // q = qz(yaw) * qx(roll) * qy(pitch), w-first, in the frame it is given in
  auto mul = [](const QuatWxyz& a, const QuatWxyz& b) {
    return QuatWxyz{a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                    a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                    a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                    a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
  };
  return mul(mul({std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)}, {std::cos(roll_about_x / 2), std::sin(roll_about_x / 2), 0, 0}),
             {std::cos(pitch_about_y / 2), 0, std::sin(pitch_about_y / 2), 0});
}
Odometry level_north() {
  Odometry o;
  o.timestamp = o.timestamp_sample = 1000000;
  return o;
}
}  // namespace

TEST(Px4Frames, VectorsHandComputed) {
  expect_vec(ned_to_enu({10, 20, -5}), {20, 10, 5});  // 10 m north, 20 m east, 5 m up
  expect_vec(enu_to_ned({20, 10, 5}), {10, 20, -5});
  expect_vec(frd_to_flu({1, 2, 3}), {1, -2, -3});
  expect_vec(flu_to_frd({1, -2, -3}), {1, 2, 3});
  const Vec3 v{0.3, -1.7, 2.9};
  expect_vec(enu_to_ned(ned_to_enu(v)), v, 0);
  expect_vec(flu_to_frd(frd_to_flu(v)), v, 0);
}

TEST(Px4Frames, AttitudeHandComputed) {
  // Level, facing north: in ENU yawed +90 deg.
  expect_quat(ned_frd_to_enu_flu({1, 0, 0, 0}), {0, 0, kS, kS});
  // Facing east (NED yaw +90 deg): ENU yaw 0.
  expect_quat(ned_frd_to_enu_flu({kS, 0, 0, kS}), {0, 0, 0, 1});
  // Facing west (NED yaw -90 deg): ENU yaw 180 deg.
  expect_quat(ned_frd_to_enu_flu({kS, 0, 0, -kS}), {0, 0, 1, 0});
  // Facing east, right wing down 30 deg (FRD roll +30): FLU roll +30 (left wing up).
  expect_quat(ned_frd_to_enu_flu(px4_q(90 * kDeg, 30 * kDeg)), {std::sin(15 * kDeg), 0, 0, std::cos(15 * kDeg)});
  // Facing east, nose up 20 deg (FRD pitch +20): a rotation of -20 deg about FLU y.
  expect_quat(ned_frd_to_enu_flu(px4_q(90 * kDeg, 0, 20 * kDeg)), {0, -std::sin(10 * kDeg), 0, std::cos(10 * kDeg)});
  // The result is canonical: unit norm, w >= 0.
  const QuatXyzw q = ned_frd_to_enu_flu({-0.5, 0.5, -0.5, 0.5});
  EXPECT_GE(q[3], 0.0);
  EXPECT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 1e-12);
}

TEST(Px4Frames, AttitudeRoundTripAndRotations) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 200; ++i) {
    QuatWxyz q{n(rng), n(rng), n(rng), n(rng)};
    const double s = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (double& c : q) c /= s;
    const QuatXyzw e = ned_frd_to_enu_flu(q);
    expect_quat(enu_flu_to_ned_frd(e), q, 1e-12);
    // A body vector in FRD rotated into NED equals the same vector in FLU rotated into ENU, then to NED.
    const Vec3 b_frd{n(rng), n(rng), n(rng)};
    const QuatXyzw q_xyzw{q[1], q[2], q[3], q[0]};
    const Vec3 w_ned = rotate(q_xyzw, b_frd);
    expect_vec(enu_to_ned(rotate(e, frd_to_flu(b_frd))), w_ned, 1e-12);
    expect_vec(rotate_inverse(e, rotate(e, b_frd)), b_frd, 1e-12);
  }
}

TEST(Px4Frames, OdometryHandComputed) {
  Odometry o = level_north();
  o.q = {float(kS), 0, 0, float(kS)};  // facing east
  o.position = {10, 20, -5};
  o.velocity_frame = kVelocityFrameNed;
  o.velocity = {0, 2, -1};  // 2 m/s east, climbing 1 m/s
  o.angular_velocity = {0.1f, 0.2f, 0.3f};
  OdometryData d;
  std::string why;
  ASSERT_EQ(odometry_to_ros(o, &d, &why), OdometryError::kNone) << why;
  expect_vec(d.position, {20, 10, 5});
  expect_quat(d.orientation, {0, 0, 0, 1});
  expect_vec(d.linear_velocity, {2, 0, 1});  // body FLU: forward and up
  expect_vec(d.angular_velocity, {0.1, -0.2, -0.3});
  EXPECT_NEAR(d.stamp.seconds(), 1.0, 1e-9);
  // The same velocity given in BODY_FRD: forward 2, down -1.
  o.velocity_frame = kVelocityFrameBodyFrd;
  o.velocity = {2, 0, -1};
  ASSERT_EQ(odometry_to_ros(o, &d, &why), OdometryError::kNone) << why;
  expect_vec(d.linear_velocity, {2, 0, 1});
  // timestamp_sample 0: timestamp is the stamp.
  o.timestamp_sample = 0;
  o.timestamp = 2500000;
  ASSERT_EQ(odometry_to_ros(o, &d, &why), OdometryError::kNone);
  EXPECT_NEAR(d.stamp.seconds(), 2.5, 1e-9);
}

TEST(Px4Frames, OdometryRoundTrip) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0, 1);
  for (std::uint8_t vf : {std::uint8_t(kVelocityFrameNed), std::uint8_t(kVelocityFrameBodyFrd)}) {
    for (int i = 0; i < 50; ++i) {
      OdometryData a;
      a.position = {n(rng) * 10, n(rng) * 10, n(rng) * 10};
      QuatXyzw q{n(rng), n(rng), n(rng), n(rng)};
      const double s = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (double& c : q) c /= s;
      a.orientation = q;
      a.linear_velocity = {n(rng), n(rng), n(rng)};
      a.angular_velocity = {n(rng), n(rng), n(rng)};
      Odometry p;
      odometry_from_ros(a, 1234567, vf, &p);
      EXPECT_EQ(p.velocity_frame, vf);
      EXPECT_EQ(p.pose_frame, kPoseFrameNed);
      EXPECT_EQ(p.timestamp, 1234567u);
      OdometryData b;
      std::string why;
      ASSERT_EQ(odometry_to_ros(p, &b, &why), OdometryError::kNone) << why;
      expect_vec(b.position, a.position, 1e-5 * 40);
      expect_quat(b.orientation, a.orientation, 1e-6);
      expect_vec(b.linear_velocity, a.linear_velocity, 1e-5);
      expect_vec(b.angular_velocity, a.angular_velocity, 1e-6);
      EXPECT_NEAR(b.stamp.seconds(), 1.234567, 1e-9);
    }
  }
}

TEST(Px4Frames, MalformedOdometryRefused) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  OdometryData d;
  std::string why;
  auto check = [&](Odometry o, OdometryError want, const char* word) {
    why.clear();
    EXPECT_EQ(odometry_to_ros(o, &d, &why), want) << odometry_error_name(want);
    EXPECT_NE(why.find(word), std::string::npos) << why;
    EXPECT_EQ(why.find('\n'), std::string::npos);
  };
  Odometry o = level_north();
  o.position[2] = nan;
  check(o, OdometryError::kNonFinite, "position");
  o = level_north();
  o.q[0] = nan;  // PX4's "attitude invalid"
  check(o, OdometryError::kNonFinite, "quaternion");
  o = level_north();
  o.velocity[1] = std::numeric_limits<float>::infinity();
  check(o, OdometryError::kNonFinite, "velocity");
  o = level_north();
  o.angular_velocity[0] = nan;
  check(o, OdometryError::kNonFinite, "angular_velocity");
  o = level_north();
  o.q = {0, 0, 0, 0};
  check(o, OdometryError::kZeroQuaternion, "zero quaternion");
  o = level_north();
  o.q = {2, 0, 0, 0};
  check(o, OdometryError::kNotUnitQuaternion, "norm");
  o = level_north();
  o.pose_frame = kPoseFrameFrd;
  check(o, OdometryError::kPoseFrame, "pose_frame 2");
  o.pose_frame = kPoseFrameUnknown;
  check(o, OdometryError::kPoseFrame, "pose_frame 0");
  o.pose_frame = 7;
  check(o, OdometryError::kPoseFrame, "pose_frame 7");
  o = level_north();
  o.velocity_frame = kVelocityFrameFrd;
  check(o, OdometryError::kVelocityFrame, "velocity_frame 2");
  o.velocity_frame = kVelocityFrameUnknown;
  check(o, OdometryError::kVelocityFrame, "velocity_frame 0");
}

TEST(Px4Frames, Microseconds) {
  EXPECT_EQ(to_us(1.5), 1500000u);
  EXPECT_EQ(to_us(0.02 * 3), 60000u);
  EXPECT_EQ(to_us(-1.0), 0u);
  EXPECT_EQ(to_us(std::numeric_limits<double>::quiet_NaN()), 0u);
  EXPECT_DOUBLE_EQ(to_seconds(2500000), 2.5);
}

namespace {
struct Quad {
  plugins::QuadrotorDynamics dyn;
  ParameterDeclarer decl;
  Quad() {
    dyn.declare_parameters(decl);
    InitContext ctx;
    ctx.instance = "dynamics.quadrotor";
    std::string err;
    EXPECT_TRUE(dyn.init(ctx, &err)) << err;
  }
};
}  // namespace

TEST(Px4Setpoints, LimitsOfTheHummingbird) {
  Quad q;
  VehicleLimits lim;
  std::string why;
  ASSERT_TRUE(probe_limits(q.dyn, &lim, &why)) << why;
  const quad::Params<double> P;  // the plugin's defaults
  const double s = P.max_rotor_speed * P.max_rotor_speed;
  EXPECT_NEAR(lim.max_rotor_speed, P.max_rotor_speed, 1e-6);
  EXPECT_EQ(lim.rotors, 4);
  EXPECT_NEAR(lim.hover_thrust, P.mass * P.gravity, 1e-4);
  // F = kF sum w^2; tau_x = kF L (s2 - s4); tau_y = kF L (s3 - s1); tau_z = kF kM (s1 - s2 + s3 - s4).
  EXPECT_NEAR(lim.max_thrust, 4 * P.kF * s, 1e-3 * 4 * P.kF * s);
  EXPECT_NEAR(lim.max_torque[0], P.kF * P.arm_length * s, 1e-3 * P.kF * P.arm_length * s);
  EXPECT_NEAR(lim.max_torque[1], P.kF * P.arm_length * s, 1e-3 * P.kF * P.arm_length * s);
  EXPECT_NEAR(lim.max_torque[2], 2 * P.kF * P.kM * s, 1e-3 * 2 * P.kF * P.kM * s);
}

TEST(Px4Setpoints, NormalisedThrustTorqueAndMotors) {
  VehicleLimits lim;
  lim.max_thrust = 24.0;
  lim.max_torque = {1.0, 1.0, 0.2};
  lim.max_rotor_speed = 800.0;
  lim.rotors = 4;
  WrenchData w;
  w.force = {0, 0, 12.0};          // up, FLU
  w.torque = {0.5, 0.25, -0.1};    // roll left-wing-up, pitch nose-down, yaw right (FLU)
  std::array<float, 3> th, tq;
  normalise_wrench(w, lim, &th, &tq);
  EXPECT_FLOAT_EQ(th[0], 0.f);
  EXPECT_FLOAT_EQ(th[1], 0.f);
  EXPECT_FLOAT_EQ(th[2], -0.5f);   // FRD: up is -z
  EXPECT_FLOAT_EQ(tq[0], 0.5f);
  EXPECT_FLOAT_EQ(tq[1], -0.25f);
  EXPECT_FLOAT_EQ(tq[2], 0.5f);
  const WrenchData back = denormalise_wrench(th, tq, lim);
  expect_vec(back.force, w.force, 1e-6);
  expect_vec(back.torque, w.torque, 1e-6);
  // Saturation at +-1.
  w.force[2] = 100;
  w.torque = {-5, 0, 0};
  normalise_wrench(w, lim, &th, &tq);
  EXPECT_FLOAT_EQ(th[2], -1.f);
  EXPECT_FLOAT_EQ(tq[0], -1.f);
  // Motors: thrust fraction (w / w_max)^2, unused NaN.
  std::array<float, 12> c;
  motors_from_rotor_speeds({400, 800, 0, 1000}, lim, &c);
  EXPECT_FLOAT_EQ(c[0], 0.25f);
  EXPECT_FLOAT_EQ(c[1], 1.f);
  EXPECT_FLOAT_EQ(c[2], 0.f);
  EXPECT_FLOAT_EQ(c[3], 1.f);  // above full speed: clamped
  for (int i = 4; i < 12; ++i) EXPECT_TRUE(std::isnan(c[i]));
  const std::vector<double> ws = rotor_speeds_from_motors(c, lim);
  ASSERT_EQ(ws.size(), 4u);
  EXPECT_NEAR(ws[0], 400, 1e-3);
  EXPECT_NEAR(ws[1], 800, 1e-3);
  EXPECT_NEAR(ws[2], 0, 1e-9);
  c[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(rotor_speeds_from_motors(c, lim)[0], 0.0);
}
