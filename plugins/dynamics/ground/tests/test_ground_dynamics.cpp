// The ground dynamics plugins (diff_drive, omni, ackermann, diff_drive_wheels):
// kinematics against closed forms, velocity and acceleration limits, the
// actuator lag, the command delay, odometry conversions, the brake failsafe
// and parameter errors.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ground_dynamics.hpp"

using mppi::BatchView;
using mppi::ParamValue;
using mppi::plugins::AckermannDynamics;
using mppi::plugins::DiffDriveDynamics;
using mppi::plugins::DiffDriveWheelsDynamics;
using mppi::plugins::GroundDynamics;
using mppi::plugins::OmniDynamics;
using Params = std::map<std::string, ParamValue>;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A plugin with its declared defaults, then `params`, initialised with
// controller step dt. Null and *error on failure (bad value or init error).
template <class D>
std::unique_ptr<D> make(const Params& params, double dt = 0.1, std::string* error = nullptr) {
  auto d = std::make_unique<D>();
  mppi::ParameterDeclarer decl;
  d->declare_parameters(decl);
  for (const auto& s : decl.specs()) s->assign(s->default_value);
  std::string why;
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = decl.find(k);
    if (!s) {
      ADD_FAILURE() << "no parameter " << k;
      return nullptr;
    }
    if (!s->IsValid(v, &why)) {
      if (error) *error = k + ": " + why;
      return nullptr;
    }
    s->assign(v);
  }
  mppi::InitContext ctx;
  ctx.instance = "dynamics";
  ctx.dt = dt;
  if (!d->init(ctx, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  return d;
}

template <class D>
std::unique_ptr<D> make_ok(const Params& params, double dt = 0.1) {
  std::string err;
  auto d = make<D>(params, dt, &err);
  EXPECT_NE(d, nullptr) << err;
  return d;
}

// One lane stepped n times under controls u(t).
template <class F>
std::vector<float> roll(const GroundDynamics& d, std::vector<float> x, int n, float dt, F&& u_of_t) {
  const int nx = d.nx(), nu = d.nu();
  std::vector<float> xn(static_cast<size_t>(nx)), u(static_cast<size_t>(nu));
  for (int t = 0; t < n; ++t) {
    u_of_t(t, u.data());
    d.step(BatchView<const float>{x.data(), 1, nx, 1, 1}, BatchView<const float>{u.data(), 1, nu, 1, 1}, dt,
           BatchView<float>{xn.data(), 1, nx, 1, 1});
    x = xn;
  }
  return x;
}
std::vector<float> roll_const(const GroundDynamics& d, std::vector<float> x, int n, float dt, std::vector<float> u) {
  return roll(d, std::move(x), n, dt, [&](int, float* o) { std::copy(u.begin(), u.end(), o); });
}

// The explicit Euler model's own closed form for constant (v, w) from heading
// th0: th_k = th0 + k w dt, x_n = v dt sum_k cos(th_k), y_n = v dt sum_k sin(th_k)
// (geometric sum), in double.
void euler_circle(double v, double w, double th0, double dt, int n, double* x, double* y) {
  const std::complex<double> a = std::polar(1.0, th0), q = std::polar(1.0, w * dt);
  const std::complex<double> sum = std::abs(w * dt) < 1e-12 ? a * double(n) : a * (1.0 - std::pow(q, n)) / (1.0 - q);
  *x = v * dt * sum.real();
  *y = v * dt * sum.imag();
}

std::vector<std::string> names(const mppi::VectorSpec& s) {
  std::vector<std::string> n;
  for (const auto& e : s.elements) n.push_back(e.name);
  return n;
}

}  // namespace

// ---- layouts -------------------------------------------------------------------

TEST(GroundDynamics, StateAndControlLayoutsFollowTheParameters) {
  using V = std::vector<std::string>;
  EXPECT_EQ(names(make_ok<DiffDriveDynamics>({})->state_spec()), (V{"x", "y", "theta"}));
  EXPECT_EQ(names(make_ok<DiffDriveDynamics>({})->control_spec()), (V{"vx", "wz"}));
  EXPECT_EQ(names(make_ok<DiffDriveDynamics>({{"acceleration_limits", true}})->state_spec()),
            (V{"x", "y", "theta", "vx", "wz"}));
  EXPECT_EQ(names(make_ok<DiffDriveDynamics>({{"actuator_time_constant", 0.2}})->state_spec()),
            (V{"x", "y", "theta", "vx", "wz"}));
  EXPECT_EQ(names(make_ok<OmniDynamics>({{"acceleration_limits", true}, {"command_delay", 0.2}})->state_spec()),
            (V{"x", "y", "theta", "vx", "vy", "wz", "delay_pending"}));
  EXPECT_EQ(names(make_ok<OmniDynamics>({})->control_spec()), (V{"vx", "vy", "wz"}));
  EXPECT_EQ(names(make_ok<AckermannDynamics>({})->control_spec()), (V{"vx", "steer"}));
  EXPECT_EQ(names(make_ok<AckermannDynamics>({{"steering", std::string("curvature")}, {"acceleration_limits", true}})
                      ->state_spec()),
            (V{"x", "y", "theta", "vx", "kappa"}));
  EXPECT_EQ(names(make_ok<DiffDriveWheelsDynamics>({})->control_spec()), (V{"wl", "wr"}));
  EXPECT_EQ(names(make_ok<DiffDriveWheelsDynamics>({{"command_delay", 0.1}})->state_spec()),
            (V{"x", "y", "theta", "delay_pending"}));
  // The core's pose rule reads x, y, theta (planar).
  auto d = make_ok<OmniDynamics>({{"acceleration_limits", true}});
  std::string err;
  ASSERT_TRUE(d->bind_pose_layout(&err)) << err;
  EXPECT_EQ(d->pose_layout().x, 0);
  EXPECT_EQ(d->pose_layout().y, 1);
  EXPECT_EQ(d->pose_layout().yaw, 2);
  EXPECT_EQ(d->pose_layout().z, -1);
}

// ---- kinematics ------------------------------------------------------------------

TEST(GroundDynamics, DiffDriveStraightLine) {
  auto d = make_ok<DiffDriveDynamics>({});
  const auto x = roll_const(*d, {1.f, -2.f, 0.3f}, 50, 0.1f, {0.4f, 0.f});
  EXPECT_NEAR(x[0], 1.0 + 0.4 * 5.0 * std::cos(0.3), 1e-5);
  EXPECT_NEAR(x[1], -2.0 + 0.4 * 5.0 * std::sin(0.3), 1e-5);
  EXPECT_FLOAT_EQ(x[2], 0.3f);
}

TEST(GroundDynamics, DiffDriveCircleOfRadiusVOverW) {
  auto d = make_ok<DiffDriveDynamics>({});
  const double v = 0.5, w = 1.25, dt = 0.004;
  const int n = static_cast<int>(std::round(2.0 * kPi / w / dt));  // one full turn
  double xe, ye;
  for (int steps : {n / 4, n / 2, n}) {
    const auto x = roll_const(*d, {0.f, 0.f, 0.f}, steps, float(dt), {float(v), float(w)});
    euler_circle(v, w, 0.0, dt, steps, &xe, &ye);
    // the discrete model's own closed form, to float rounding (of the heading, mostly)
    EXPECT_NEAR(x[0], xe, 5e-5) << steps;
    EXPECT_NEAR(x[1], ye, 5e-5) << steps;
    // ... and the continuous circle about (0, v/w) of radius v/w, to O(v dt)
    const double tt = steps * dt;
    EXPECT_NEAR(x[0], v / w * std::sin(w * tt), 2.5e-3);
    EXPECT_NEAR(x[1], v / w * (1.0 - std::cos(w * tt)), 2.5e-3);
    EXPECT_NEAR(std::hypot(x[0], x[1] - v / w), v / w, 2.5e-3);
  }
}

TEST(GroundDynamics, OmniMovesSidewaysAndTurns) {
  auto d = make_ok<OmniDynamics>({});
  // vy only at heading pi/2: body left is world -x.
  auto x = roll_const(*d, {0.f, 0.f, float(kPi / 2)}, 20, 0.1f, {0.f, 0.3f, 0.f});
  EXPECT_NEAR(x[0], -0.6, 1e-5);
  EXPECT_NEAR(x[1], 0.0, 1e-5);
  // vx and vy together with a turn: the Euler sum of the body velocity rotated by theta_k.
  const double vx = 0.2, vy = 0.1, w = 0.5, dt = 0.01;
  x = roll_const(*d, {0.f, 0.f, 0.f}, 300, float(dt), {float(vx), float(vy), float(w)});
  double ax, ay, bx, by;
  euler_circle(vx, w, 0.0, dt, 300, &ax, &ay);
  euler_circle(vy, w, kPi / 2, dt, 300, &bx, &by);
  EXPECT_NEAR(x[0], ax + bx, 5e-5);
  EXPECT_NEAR(x[1], ay + by, 5e-5);
  EXPECT_NEAR(x[2], 300 * w * dt, 1e-5);
}

TEST(GroundDynamics, AckermannSteeringAngleAndCurvatureAgree) {
  const double L = 0.4, delta = 0.3, v = 0.6, dt = 0.01;
  auto a = make_ok<AckermannDynamics>({{"wheelbase", L}, {"min_turning_radius", 0.1}});
  auto c = make_ok<AckermannDynamics>({{"steering", std::string("curvature")}, {"min_turning_radius", 0.1}});
  const double kappa = std::tan(delta) / L;
  const auto xa = roll_const(*a, {0.f, 0.f, 0.f}, 400, float(dt), {float(v), float(delta)});
  const auto xc = roll_const(*c, {0.f, 0.f, 0.f}, 400, float(dt), {float(v), float(kappa)});
  double xe, ye;
  euler_circle(v, v * kappa, 0.0, dt, 400, &xe, &ye);
  for (const auto& x : {xa, xc}) {
    EXPECT_NEAR(x[0], xe, 5e-5);
    EXPECT_NEAR(x[1], ye, 5e-5);
    EXPECT_NEAR(x[2], 400 * v * kappa * dt, 5e-5);
  }
}

TEST(GroundDynamics, WheelModelIsTheTaskModel) {
  // x' = r/2 (wl + wr) cos th, theta' = r/L (wl - wr): a diff drive with
  // v = r/2 (wl + wr), w = r/L (wl - wr); left faster turns positive.
  const double r = 0.2, L = 0.5, wl = 0.45, wr = 0.3;
  auto d = make_ok<DiffDriveWheelsDynamics>({{"wheel_radius", r}, {"track_width", L}});
  const double v = r / 2 * (wl + wr), w = r / L * (wl - wr), dt = 0.05;
  const auto x = roll_const(*d, {0.f, 0.f, 0.2f}, 100, float(dt), {float(wl), float(wr)});
  double xe, ye;
  euler_circle(v, w, 0.2, dt, 100, &xe, &ye);
  EXPECT_NEAR(x[0], xe, 2e-5);
  EXPECT_NEAR(x[1], ye, 2e-5);
  EXPECT_NEAR(x[2], 0.2 + 100 * w * dt, 2e-5);
  EXPECT_GT(x[2], 0.2f);
  // Defaults: r = 1, L = 1, wheel speeds in [-0.35, 0.5].
  auto def = make_ok<DiffDriveWheelsDynamics>({});
  float lo[2], hi[2];
  def->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(lo[0], -0.35f);
  EXPECT_FLOAT_EQ(hi[1], 0.5f);
  const auto y = roll_const(*def, {0.f, 0.f, 0.f}, 1, 1.f, {0.5f, 0.5f});
  EXPECT_FLOAT_EQ(y[0], 0.5f);
}

TEST(GroundDynamics, BatchStepMatchesOneLaneAtATime) {
  for (int model = 0; model < 4; ++model) {
    std::unique_ptr<GroundDynamics> d;
    const Params p = {{"acceleration_limits", true}, {"actuator_time_constant", 0.3}, {"command_delay", 0.2}};
    if (model == 0) d = make_ok<DiffDriveDynamics>(p);
    if (model == 1) d = make_ok<OmniDynamics>(p);
    if (model == 2) d = make_ok<AckermannDynamics>(p);
    if (model == 3) d = make_ok<DiffDriveWheelsDynamics>(p);
    const float prev[3] = {0.2f, -0.1f, 0.3f};
    d->observe(nullptr, 0.0, prev);
    d->observe(nullptr, 0.1, prev);
    const int nx = d->nx(), nu = d->nu(), L = 37, S = 40;
    std::vector<float> X(size_t(nx) * S), U(size_t(nu) * S), XN(size_t(nx) * S, -7.f);
    for (int k = 0; k < L; ++k) {
      for (int i = 0; i < nx; ++i) X[size_t(i) * S + k] = 0.05f * float((i + 1) * ((k % 5) - 2));
      X[size_t(nx - 1) * S + k] = float(k % 2);  // delay_pending on every other lane
      for (int j = 0; j < nu; ++j) U[size_t(j) * S + k] = 0.1f * float(((k + j) % 7) - 3);
    }
    d->step(BatchView<const float>{X.data(), 1, nx, L, S}, BatchView<const float>{U.data(), 1, nu, L, S}, 0.1f,
            BatchView<float>{XN.data(), 1, nx, L, S});
    for (int k = 0; k < L; ++k) {
      std::vector<float> x1(static_cast<size_t>(nx)), u1(static_cast<size_t>(nu)), o1(static_cast<size_t>(nx));
      for (int i = 0; i < nx; ++i) x1[size_t(i)] = X[size_t(i) * S + k];
      for (int j = 0; j < nu; ++j) u1[size_t(j)] = U[size_t(j) * S + k];
      d->step(BatchView<const float>{x1.data(), 1, nx, 1, 1}, BatchView<const float>{u1.data(), 1, nu, 1, 1}, 0.1f,
              BatchView<float>{o1.data(), 1, nx, 1, 1});
      for (int i = 0; i < nx; ++i) EXPECT_EQ(XN[size_t(i) * S + k], o1[size_t(i)]) << model << " " << k << " " << i;
    }
    EXPECT_EQ(XN[size_t(0) * S + L], -7.f) << "a lane past `lanes` was written";
  }
}

// ---- limits ------------------------------------------------------------------------

TEST(GroundDynamics, VelocityBoundsProjectTheControls) {
  auto d = make_ok<OmniDynamics>({{"vx_max", 0.8}, {"vx_min", -0.2}, {"vy_max", 0.3}, {"wz_max", 1.0}});
  float lo[3], hi[3];
  d->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(lo[0], -0.2f);
  EXPECT_FLOAT_EQ(hi[0], 0.8f);
  EXPECT_FLOAT_EQ(lo[1], -0.3f);
  EXPECT_FLOAT_EQ(hi[2], 1.0f);
  // two steps, three lanes (stride 4)
  std::vector<float> u = {2.f, -2.f, 0.5f, 9.f, 1.f, -1.f, 0.1f, 9.f, 5.f, -5.f, -0.5f, 9.f,
                          -1.f, 0.7f, 0.f, 9.f, 0.f, 0.f, 0.f, 9.f, 0.f, 0.f, 0.f, 9.f};
  d->project_controls(BatchView<float>{u.data(), 2, 3, 3, 4});
  const std::vector<float> want = {0.8f, -0.2f, 0.5f, 9.f, 0.3f, -0.3f, 0.1f, 9.f, 1.f, -1.f, -0.5f, 9.f,
                                   -0.2f, 0.7f, 0.f, 9.f, 0.f, 0.f, 0.f, 9.f, 0.f, 0.f, 0.f, 9.f};
  EXPECT_EQ(u, want);
}

// The reference's speed limit scales every velocity bound of the projection
// by limit / vx_max (Nav2's speed limit); a limit at or above vx_max, or none
// (0), leaves the bounds as they are; the Ackermann steering is no velocity.
TEST(GroundDynamics, SpeedLimitOfTheReferenceScalesTheVelocityBounds) {
  auto d = make_ok<OmniDynamics>({{"vx_max", 0.8}, {"vx_min", -0.2}, {"vy_max", 0.4}, {"wz_max", 1.0}});
  mppi::Reference ref;
  ref.speed_limit = 0.2;  // a quarter of vx_max
  d->set_reference(ref);
  EXPECT_FLOAT_EQ(d->speed_factor(), 0.25f);
  std::vector<float> u = {2.f, -2.f, 2.f, -2.f, 2.f, -2.f};  // one step, two lanes: vx, vy, wz
  d->project_controls(BatchView<float>{u.data(), 1, 3, 2, 2});
  EXPECT_EQ(u, (std::vector<float>{0.2f, -0.05f, 0.1f, -0.1f, 0.25f, -0.25f}));
  float lo[3], hi[3];
  d->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(hi[0], 0.8f) << "the bounds the YAML gives stay what control_bounds() reports";
  for (double lifted : {0.0, 0.8, 5.0}) {
    ref.speed_limit = lifted;
    d->set_reference(ref);
    EXPECT_EQ(d->speed_factor(), 1.f) << lifted;
    u = {2.f, -2.f, 2.f, -2.f, 2.f, -2.f};
    d->project_controls(BatchView<float>{u.data(), 1, 3, 2, 2});
    EXPECT_EQ(u, (std::vector<float>{0.8f, -0.2f, 0.4f, -0.4f, 1.f, -1.f})) << lifted;
  }
  auto a = make_ok<AckermannDynamics>({{"vx_max", 1.0}, {"vx_min", -0.5}, {"min_turning_radius", 1.0},
                                       {"steering", std::string("curvature")}});
  ref.speed_limit = 0.5;
  a->set_reference(ref);
  std::vector<float> ua = {3.f, 3.f};
  a->project_controls(BatchView<float>{ua.data(), 1, 2, 1, 1});
  EXPECT_FLOAT_EQ(ua[0], 0.5f);
  EXPECT_FLOAT_EQ(ua[1], 1.0f) << "the curvature bound is not scaled";
  // Wheels: the fastest forward speed is r * wheel_speed_max (2 m/s here).
  auto w = make_ok<DiffDriveWheelsDynamics>({{"wheel_radius", 0.5}, {"wheel_speed_max", 4.0},
                                             {"wheel_speed_min", -4.0}});
  ref.speed_limit = 1.0;
  w->set_reference(ref);
  EXPECT_FLOAT_EQ(w->speed_factor(), 0.5f);
  std::vector<float> uw = {9.f, 9.f};
  w->project_controls(BatchView<float>{uw.data(), 1, 2, 1, 1});
  EXPECT_FLOAT_EQ(uw[0], 2.f);
  EXPECT_FLOAT_EQ(uw[1], 2.f);
}

TEST(GroundDynamics, AccelerationLimitedRampAndDecelerationBound) {
  auto d = make_ok<DiffDriveDynamics>(
      {{"acceleration_limits", true}, {"ax_max", 1.0}, {"ax_min", -0.5}, {"az_max", 2.0}, {"vx_max", 1.0}});
  const float dt = 0.1f;
  std::vector<float> x = {0.f, 0.f, 0.f, 0.f, 0.f};
  double px = 0.0;
  for (int k = 1; k <= 8; ++k) {  // accelerate toward 0.5 m/s at 1 m/s^2: +0.1 per step, then held
    x = roll_const(*d, x, 1, dt, {0.5f, 0.f});
    const double v = std::min(0.1 * k, 0.5);
    px += v * dt;  // the pose moves with the velocity reached in the step
    EXPECT_NEAR(x[3], v, 1e-6) << k;
    EXPECT_NEAR(x[0], px, 1e-6) << k;
  }
  for (int k = 1; k <= 12; ++k) {  // command 0: decelerate at 0.5 m/s^2 (ax_min), -0.05 per step
    x = roll_const(*d, x, 1, dt, {0.f, 0.f});
    EXPECT_NEAR(x[3], std::max(0.5 - 0.05 * k, 0.0), 1e-6) << k;
  }
  // Reversing from rest accelerates at ax_max (|v| grows), braking a reverse at |ax_min|.
  x = roll_const(*d, {0.f, 0.f, 0.f, 0.f, 0.f}, 2, dt, {-0.35f, 0.f});
  EXPECT_NEAR(x[3], -0.2, 1e-6);
  x = roll_const(*d, x, 1, dt, {0.f, 0.f});
  EXPECT_NEAR(x[3], -0.15, 1e-6);
  // Yaw rate both ways at az_max.
  x = roll_const(*d, {0.f, 0.f, 0.f, 0.f, 1.f}, 1, dt, {0.f, -1.f});
  EXPECT_NEAR(x[4], 0.8, 1e-6);
  // A command within the bounds is reached in one step, exactly.
  x = roll_const(*d, {0.f, 0.f, 0.f, 0.3f, 0.f}, 1, dt, {0.35f, 0.1f});
  EXPECT_EQ(x[3], 0.35f);
  EXPECT_EQ(x[4], 0.1f);
}

TEST(GroundDynamics, AckermannRefusesReversingWhenNotAllowed) {
  auto no = make_ok<AckermannDynamics>({{"allow_reverse", false}, {"vx_min", -0.5}});
  auto yes = make_ok<AckermannDynamics>({{"allow_reverse", true}, {"vx_min", -0.5}});
  float lo[2], hi[2];
  no->control_bounds(lo, hi);
  EXPECT_EQ(lo[0], 0.f);
  yes->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(lo[0], -0.5f);
  std::vector<float> u = {-0.3f, 0.1f};
  no->project_controls(BatchView<float>{u.data(), 1, 2, 1, 1});
  EXPECT_EQ(u[0], 0.f);
  u = {-0.3f, 0.1f};
  yes->project_controls(BatchView<float>{u.data(), 1, 2, 1, 1});
  EXPECT_FLOAT_EQ(u[0], -0.3f);
}

TEST(GroundDynamics, AckermannMinTurningRadiusBoundsTheCurvature) {
  const double L = 0.5, R = 1.25;
  auto a = make_ok<AckermannDynamics>({{"wheelbase", L}, {"min_turning_radius", R}});
  auto c = make_ok<AckermannDynamics>({{"steering", std::string("curvature")}, {"min_turning_radius", R}});
  float lo[2], hi[2];
  a->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(hi[1], float(std::atan(L / R)));
  EXPECT_FLOAT_EQ(lo[1], -float(std::atan(L / R)));
  c->control_bounds(lo, hi);
  EXPECT_FLOAT_EQ(hi[1], float(1.0 / R));
  // Full steering, projected, then driven: the yaw rate is v / R (radius R).
  std::vector<float> u = {0.5f, 1.5f};
  a->project_controls(BatchView<float>{u.data(), 1, 2, 1, 1});
  const auto x = roll_const(*a, {0.f, 0.f, 0.f}, 10, 0.1f, u);
  EXPECT_NEAR(x[2], 10 * 0.1 * 0.5 / R, 1e-5);
  u = {0.5f, -50.f};
  c->project_controls(BatchView<float>{u.data(), 1, 2, 1, 1});
  EXPECT_FLOAT_EQ(u[1], -float(1.0 / R));
}

// ---- lag and delay ------------------------------------------------------------------

TEST(GroundDynamics, ActuatorLagIsAFirstOrderExponentialResponse) {
  const double tau = 0.5, dt = 0.01;
  auto d = make_ok<OmniDynamics>({{"actuator_time_constant", tau}});
  std::vector<float> x = {0.f, 0.f, 0.f, 0.f, 0.f, 0.f};
  for (int k = 1; k <= 150; ++k) {
    x = roll_const(*d, x, 1, float(dt), {1.f, -0.5f, 2.f});
    const double r = 1.0 - std::exp(-k * dt / tau);  // v(t) = u (1 - exp(-t / tau)) at t = k dt
    ASSERT_NEAR(x[3], r, 5e-6) << k;
    ASSERT_NEAR(x[4], -0.5 * r, 5e-6) << k;
    ASSERT_NEAR(x[5], 2.0 * r, 1e-5) << k;
  }
  EXPECT_NEAR(x[3], 1.0 - std::exp(-3.0), 5e-6);  // three time constants
  // The lag acts within the acceleration limits: the bound wins when it is tighter.
  auto b = make_ok<DiffDriveDynamics>(
      {{"actuator_time_constant", 0.05}, {"acceleration_limits", true}, {"ax_max", 1.0}});
  const auto y = roll_const(*b, {0.f, 0.f, 0.f, 0.f, 0.f}, 1, 0.1f, {0.5f, 0.f});
  EXPECT_NEAR(y[3], 0.1, 1e-6);
}

TEST(GroundDynamics, InFlightCommandsAreARingOfTheLastCommands) {
  auto d = make_ok<DiffDriveDynamics>({{"command_delay", 0.3}}, 0.1);
  ASSERT_EQ(d->delay_steps(), 3);
  const float a[2] = {0.1f, 0.01f}, b[2] = {0.2f, 0.02f}, c[2] = {0.3f, 0.03f}, e[2] = {0.4f, 0.04f},
              big[2] = {9.f, 9.f};
  for (int k = 0; k < 6; ++k) EXPECT_EQ(d->in_flight()[k], 0.f);  // nominal until commands are seen
  d->observe(nullptr, 0.0, a);
  d->observe(nullptr, 0.1, b);
  d->observe(nullptr, 0.2, c);
  EXPECT_EQ(std::vector<float>(d->in_flight(), d->in_flight() + 6),
            (std::vector<float>{0.1f, 0.01f, 0.2f, 0.02f, 0.3f, 0.03f}));
  d->observe(nullptr, 0.3, e);
  EXPECT_EQ(std::vector<float>(d->in_flight(), d->in_flight() + 6),
            (std::vector<float>{0.2f, 0.02f, 0.3f, 0.03f, 0.4f, 0.04f}));
  d->observe(nullptr, 0.4, big);  // recorded as projected (what the base executes)
  EXPECT_FLOAT_EQ(d->in_flight()[4], 0.5f);
  EXPECT_FLOAT_EQ(d->in_flight()[5], 1.9f);
  d->observe(nullptr, 0.5, nullptr);  // unknown (after a failsafe): nominal
  for (int k = 0; k < 6; ++k) EXPECT_EQ(d->in_flight()[k], 0.f);
}

// A plant that executes every command exactly `delay` after it is sent; the
// controller's model, told the previous command every cycle, predicts from
// the measured state: its first rollout step under the command it sends now
// lands on the plant's state one step after that command took effect.
TEST(GroundDynamics, DelayedCommandShowsUpExactlyAfterTheDelay) {
  const double dt = 0.1;
  const int D = 4;
  const Params limits = {{"acceleration_limits", true}, {"ax_max", 0.8}, {"az_max", 2.0}};
  Params with_delay = limits;
  with_delay["command_delay"] = D * dt;
  auto model = make_ok<DiffDriveDynamics>(with_delay, dt);
  auto plant = make_ok<DiffDriveDynamics>(limits, dt);  // the same base without delay
  ASSERT_EQ(model->delay_steps(), D);
  ASSERT_EQ(model->nx(), 6);
  auto command = [](int n, float* u) {  // an arbitrary command sequence
    u[0] = 0.3f * std::sin(0.3f * float(n));  // within the bounds (what the optimizer sends)
    u[1] = (n % 3) == 0 ? 1.f : -0.4f;
  };
  const int N = 30;
  std::vector<std::vector<float>> sent(N, std::vector<float>(2));
  for (int n = 0; n < N; ++n) command(n, sent[size_t(n)].data());
  // The plant: command n acts during [n + D, n + D + 1) steps; zero before.
  std::vector<std::vector<float>> truth(1, std::vector<float>{0.f, 0.f, 0.f, 0.f, 0.f});
  for (int t = 0; t < N + D; ++t) {
    std::vector<float> u = t >= D ? sent[size_t(t - D)] : std::vector<float>{0.f, 0.f};
    truth.push_back(roll_const(*plant, truth.back(), 1, float(dt), u));
  }
  model->observe(nullptr, 0.0, nullptr);
  for (int n = 0; n < N; ++n) {
    if (n > 0) model->observe(nullptr, n * dt, sent[size_t(n - 1)].data());
    std::vector<float> x(truth[size_t(n)]);
    x.push_back(1.f);  // measured: delay_pending
    const auto pred = roll_const(*model, x, 1, float(dt), sent[size_t(n)]);
    const auto& want = truth[size_t(n + D + 1)];
    for (int i = 0; i < 5; ++i) ASSERT_EQ(pred[size_t(i)], want[size_t(i)]) << "cycle " << n << " element " << i;
    EXPECT_EQ(pred[5], 0.f);
    // A predicted state (delay_pending 0) steps without the commands in flight.
    const auto next = roll_const(*model, pred, 1, float(dt), sent[size_t(n)]);
    const auto plain = roll_const(*plant, want, 1, float(dt), sent[size_t(n)]);
    for (int i = 0; i < 5; ++i) ASSERT_EQ(next[size_t(i)], plain[size_t(i)]);
  }
}

TEST(GroundDynamics, DelayIsRoundedToControllerStepsAndBounded) {
  EXPECT_EQ(make_ok<OmniDynamics>({{"command_delay", 0.26}}, 0.1)->delay_steps(), 3);
  EXPECT_EQ(make_ok<OmniDynamics>({{"command_delay", 0.0}}, 0.1)->delay_steps(), 0);
  std::string err;
  EXPECT_EQ(make<OmniDynamics>({{"command_delay", 2.0}}, 0.02, &err), nullptr);
  EXPECT_NE(err.find("omni: command_delay 2 s is 100 controller steps"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  EXPECT_EQ(make<OmniDynamics>({{"command_delay", 0.2}}, 0.0, &err), nullptr);
  EXPECT_NE(err.find("command_delay needs the controller step"), std::string::npos) << err;
}

// ---- conversions -----------------------------------------------------------------

TEST(GroundDynamics, OdometryRoundTripPlanarWithBodyTwist) {
  const Params p = {{"acceleration_limits", true}, {"command_delay", 0.1}};
  std::vector<std::unique_ptr<GroundDynamics>> all;
  all.push_back(make_ok<DiffDriveDynamics>(p));
  all.push_back(make_ok<OmniDynamics>(p));
  all.push_back(make_ok<AckermannDynamics>(p));
  Params pc = p;
  pc["steering"] = std::string("curvature");
  all.push_back(make_ok<AckermannDynamics>(pc));
  Params pw = p;
  pw["wheel_radius"] = 0.1;
  pw["track_width"] = 0.4;
  all.push_back(make_ok<DiffDriveWheelsDynamics>(pw));
  for (const auto& d : all) {
    SCOPED_TRACE(d->plugin_name());
    const int nx = d->nx();
    std::vector<float> x(static_cast<size_t>(nx)), back(static_cast<size_t>(nx), -1.f);
    x[0] = 1.5f;
    x[1] = -0.75f;
    x[2] = 2.5f;
    for (int i = 3; i < nx - 1; ++i) x[size_t(i)] = 0.1f * float(i);
    x[size_t(nx - 1)] = 1.f;  // delay_pending: a state from odometry is a measured one
    mppi::OdometryData odom;
    std::string err;
    ASSERT_TRUE(d->odometry_from_state(x.data(), &odom, &err)) << err;
    EXPECT_EQ(odom.position[2], 0.0);
    EXPECT_NEAR(odom.orientation[2], std::sin(1.25), 1e-7);
    EXPECT_NEAR(odom.orientation[3], std::cos(1.25), 1e-7);
    EXPECT_GT(odom.linear_velocity[0], 0.0);  // moving forward
    ASSERT_TRUE(d->state_from_odometry(odom, back.data(), &err)) << err;
    for (int i = 0; i < nx; ++i) EXPECT_NEAR(back[size_t(i)], x[size_t(i)], 2e-6) << i;
  }
  // Heading from a full quaternion (tilted): the yaw, z ignored; the body twist as is.
  auto d = make_ok<OmniDynamics>({{"acceleration_limits", true}});
  mppi::OdometryData odom;
  odom.position = {2.0, 3.0, 0.7};
  const double yaw = -2.0, pitch = 0.1;  // q = qz(yaw) qy(pitch)
  odom.orientation = {-std::sin(yaw / 2) * std::sin(pitch / 2), std::cos(yaw / 2) * std::sin(pitch / 2),
                      std::sin(yaw / 2) * std::cos(pitch / 2), std::cos(yaw / 2) * std::cos(pitch / 2)};
  odom.linear_velocity = {0.3, -0.2, 0.05};
  odom.angular_velocity = {0.01, 0.02, 0.4};
  std::vector<float> x(6);
  std::string err;
  ASSERT_TRUE(d->state_from_odometry(odom, x.data(), &err)) << err;
  EXPECT_FLOAT_EQ(x[0], 2.f);
  EXPECT_FLOAT_EQ(x[1], 3.f);
  EXPECT_NEAR(x[2], yaw, 1e-6);
  EXPECT_FLOAT_EQ(x[3], 0.3f);
  EXPECT_FLOAT_EQ(x[4], -0.2f);
  EXPECT_FLOAT_EQ(x[5], 0.4f);
}

TEST(GroundDynamics, BadOdometryIsRefusedWithOneLine) {
  auto d = make_ok<DiffDriveDynamics>({});
  mppi::OdometryData odom;
  std::vector<float> x(3, 7.f);
  std::string err;
  odom.orientation = {0, 0, 0, 0};
  EXPECT_FALSE(d->state_from_odometry(odom, x.data(), &err));
  EXPECT_NE(err.find("zero quaternion"), std::string::npos) << err;
  odom.orientation = {0, 0, 0, 1};
  odom.linear_velocity[0] = std::nan("");
  EXPECT_FALSE(d->state_from_odometry(odom, x.data(), &err));
  EXPECT_NE(err.find("diff_drive: odometry holds a NaN"), std::string::npos) << err;
  EXPECT_EQ(x, std::vector<float>(3, 7.f));
}

TEST(GroundDynamics, NormalizeStateWrapsThetaOnly) {
  auto d = make_ok<DiffDriveDynamics>({{"acceleration_limits", true}});
  std::vector<float> x = {10.f, -3.f, float(3 * kPi / 2), 0.4f, 7.f};
  d->normalize_state(x.data());
  EXPECT_NEAR(x[2], -kPi / 2, 1e-6);
  EXPECT_EQ(x[0], 10.f);
  EXPECT_EQ(x[4], 7.f);
  x[2] = float(-kPi);
  d->normalize_state(x.data());
  EXPECT_NEAR(x[2], kPi, 1e-6);
  x[2] = float(-7 * kPi + 0.1);
  d->normalize_state(x.data());
  EXPECT_NEAR(x[2], -kPi + 0.1, 1e-5);
}

TEST(GroundDynamics, CommandToActuatorsGivesTheVelocities) {
  auto d = make_ok<DiffDriveWheelsDynamics>({});
  const float u[2] = {0.25f, -0.35f};
  mppi::ActuatorsData a;
  std::string err;
  ASSERT_TRUE(d->command_to_actuators(u, &a, &err)) << err;
  ASSERT_EQ(a.velocity.size(), 2u);
  EXPECT_DOUBLE_EQ(a.velocity[0], 0.25);
  EXPECT_NEAR(a.normalized[0], 0.5, 1e-7);
  EXPECT_NEAR(a.normalized[1], -0.7, 1e-7);
}

// ---- failsafe ----------------------------------------------------------------------

TEST(GroundDynamics, BrakeDeceleratesToZeroWithinTheLimits) {
  auto d = make_ok<OmniDynamics>({{"acceleration_limits", true}, {"ax_min", -1.0}, {"ay_min", -2.0}, {"az_max", 5.0}},
                                 0.1);
  ASSERT_EQ(d->failsafe_modes(), std::vector<std::string>{"brake"});
  const std::vector<float> x = {0.f, 0.f, 0.f, 0.45f, -0.3f, 1.f};
  float u[3];
  // The estimate stays stale during a failsafe: the ramp goes on from the last brake command.
  const float want_vx[] = {0.35f, 0.25f, 0.15f, 0.05f, 0.f, 0.f};
  for (int k = 0; k < 6; ++k) {
    d->failsafe_control(GroundDynamics::kFailsafeBrake, x.data(), u);
    EXPECT_NEAR(u[0], want_vx[k], 1e-6) << k;
    EXPECT_NEAR(u[1], std::min(-0.3 + 0.2 * (k + 1), 0.0), 1e-6) << k;
    EXPECT_NEAR(u[2], std::max(1.0 - 0.5 * (k + 1), 0.0), 1e-6) << k;
  }
  // A normal cycle ends the braking: the next failsafe starts from the estimate again.
  d->observe(x.data(), 1.0, u);
  d->failsafe_control(GroundDynamics::kFailsafeBrake, x.data(), u);
  EXPECT_NEAR(u[0], 0.35f, 1e-6);
  // Without acceleration limits: zero at once.
  auto z = make_ok<DiffDriveDynamics>({});
  float uz[2] = {1.f, 1.f};
  const float xz[3] = {0.f, 0.f, 0.f};
  z->failsafe_control(0, xz, uz);
  EXPECT_EQ(uz[0], 0.f);
  EXPECT_EQ(uz[1], 0.f);
  // Ackermann holds its steering while braking.
  auto a = make_ok<AckermannDynamics>({{"acceleration_limits", true}, {"ax_min", -2.0}}, 0.1);
  const float xa[5] = {0.f, 0.f, 0.f, 0.5f, 0.2f};
  float ua[2];
  a->failsafe_control(0, xa, ua);
  EXPECT_NEAR(ua[0], 0.3f, 1e-6);
  EXPECT_FLOAT_EQ(ua[1], 0.2f);
}

// ---- parameters --------------------------------------------------------------------

TEST(GroundDynamics, InconsistentParametersAreOneLineErrorsNamingThePluginAndBoth) {
  std::string err;
  EXPECT_EQ(make<DiffDriveDynamics>({{"vx_min", 0.6}, {"vx_max", 0.5}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("diff_drive: vx_min (0.6) exceeds vx_max (0.5)"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos);
  EXPECT_EQ(make<AckermannDynamics>({{"vx_min", 1.0}, {"vx_max", 0.5}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("ackermann: vx_min (1) exceeds vx_max (0.5)"), std::string::npos) << err;
  EXPECT_EQ(make<DiffDriveWheelsDynamics>({{"wheel_speed_min", 0.2}, {"wheel_speed_max", -0.2}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("diff_drive_wheels: wheel_speed_min (0.2) exceeds wheel_speed_max (-0.2)"), std::string::npos)
      << err;
  EXPECT_EQ(make<AckermannDynamics>({{"allow_reverse", false}, {"vx_min", -1.0}, {"vx_max", -0.5}}, 0.1, &err),
            nullptr);
  EXPECT_NE(err.find("allow_reverse is false but vx_max (-0.5)"), std::string::npos) << err;
  // Ranges (checked by the core against the declarations): ax_min is negative, the time constant not.
  EXPECT_EQ(make<DiffDriveDynamics>({{"ax_min", 1.0}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("ax_min: value 1 is out of range"), std::string::npos) << err;
  EXPECT_EQ(make<OmniDynamics>({{"actuator_time_constant", -0.1}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("actuator_time_constant"), std::string::npos) << err;
  EXPECT_EQ(make<AckermannDynamics>({{"steering", std::string("wheel")}}, 0.1, &err), nullptr);
  EXPECT_NE(err.find("not one of {angle, curvature}"), std::string::npos) << err;
}

TEST(GroundDynamics, EveryParameterHasAUnitOrIsDimensionlessAndADescription) {
  std::vector<std::unique_ptr<GroundDynamics>> all;
  all.push_back(std::make_unique<DiffDriveDynamics>());
  all.push_back(std::make_unique<OmniDynamics>());
  all.push_back(std::make_unique<AckermannDynamics>());
  all.push_back(std::make_unique<DiffDriveWheelsDynamics>());
  for (const auto& d : all) {
    mppi::ParameterDeclarer decl;
    d->declare_parameters(decl);
    for (const auto& s : decl.specs()) {
      EXPECT_FALSE(s->description.empty()) << d->plugin_name() << "." << s->name;
      const bool flag = s->type == mppi::ParamType::kBool || s->type == mppi::ParamType::kString;
      EXPECT_TRUE(flag || !s->unit.empty()) << d->plugin_name() << "." << s->name;
      EXPECT_TRUE(flag || s->has_range()) << d->plugin_name() << "." << s->name;
    }
  }
}
