// The ground dynamics plugins (see ground_dynamics.hpp and docs/ground.md).
//
// The lane loop of step() is instantiated per model, with and without
// reached velocities and the delay flag, so that the per-lane code is the
// branch-free mppi::ground::step_lane() with the model known at compile time.
#include "ground_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace mppi {
namespace plugins {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr float kInf = std::numeric_limits<float>::infinity();

bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// One step of n lanes of model M (VS: with reached velocities): the model
// and the layout known at compile time, every stream its own __restrict
// parameter (GCC ignores __restrict on block-scope pointers), so that the
// loop vectorises. Streams a model does not have are null and never read.
template <int M, bool VS>
__attribute__((noinline)) void model_lanes(
    int n, const ground::ModelParams P, const ground::StepConstants C, const float* __restrict px,
    const float* __restrict py, const float* __restrict pth, const float* __restrict pv0,
    const float* __restrict pv1, const float* __restrict pv2, const float* __restrict pu0,
    const float* __restrict pu1, const float* __restrict pu2, float* __restrict ox, float* __restrict oy,
    float* __restrict oth, float* __restrict ov0, float* __restrict ov1, float* __restrict ov2) {
  for (int k = 0; k < n; ++k) {
    float x = px[k], y = py[k], th = pth[k];
    float v0 = VS ? pv0[k] : 0.f, v1 = VS ? pv1[k] : 0.f, v2 = VS && M == ground::kOmni ? pv2[k] : 0.f;
    const float u2 = M == ground::kOmni ? pu2[k] : 0.f;
    ground::step_model<M, VS>(P, C, x, y, th, v0, v1, v2, pu0[k], pu1[k], u2);
    ox[k] = x;
    oy[k] = y;
    oth[k] = th;
    if (VS) {
      ov0[k] = v0;
      ov1[k] = v1;
      if (M == ground::kOmni) ov2[k] = v2;
    }
  }
}

// The step of a block: the vectorised lanes, except for measured states
// (delay_pending = 1: the first step of every rollout with a command delay),
// which first apply the commands in flight one lane at a time.
template <int M, bool VS, bool DELAY>
void lanes(const ground::ModelParams& P, const ground::StepConstants& C, const float* in_flight,
           const BatchView<const float>& x, const BatchView<const float>& u, const BatchView<float>& xn) {
  constexpr int m = M == ground::kOmni ? 3 : 2;
  constexpr int ns = ground::kPoseDim + (VS ? m : 0);
  const int n = x.lanes;
  if (DELAY) {
    const float* flag_in = x.at(0, P.delay_flag);
    float* flag_out = xn.at(0, P.delay_flag);
    bool measured = false;
    for (int k = 0; k < n; ++k) measured = measured || flag_in[k] > 0.5f;
    if (measured) {
      for (int k = 0; k < n; ++k) {
        float s[ground::kMaxStateDim] = {}, c[ground::kMaxChannels] = {};
        for (int i = 0; i < ns; ++i) s[i] = x(0, i, k);
        for (int j = 0; j < m; ++j) c[j] = u(0, j, k);
        if (flag_in[k] > 0.5f) ground::apply_in_flight(P, C, s, in_flight);
        ground::step_lane(P, C, s, c);
        for (int i = 0; i < ns; ++i) xn(0, i, k) = s[i];
      }
      for (int k = 0; k < n; ++k) flag_out[k] = 0.f;
      return;
    }
    for (int k = 0; k < n; ++k) flag_out[k] = 0.f;
  }
  auto X = [&](int i) { return i < ns ? x.at(0, i) : nullptr; };
  auto O = [&](int i) { return i < ns ? xn.at(0, i) : nullptr; };
  model_lanes<M, VS>(n, P, C, X(0), X(1), X(2), X(3), X(4), X(5), u.at(0, 0), u.at(0, 1),
                     m > 2 ? u.at(0, 2) : nullptr, O(0), O(1), O(2), O(3), O(4), O(5));
}

using LaneFn = void (*)(const ground::ModelParams&, const ground::StepConstants&, const float*,
                        const BatchView<const float>&, const BatchView<const float>&, const BatchView<float>&);

template <int M>
LaneFn pick(bool vs, bool delay) {
  if (vs) return delay ? &lanes<M, true, true> : &lanes<M, true, false>;
  return delay ? &lanes<M, false, true> : &lanes<M, false, false>;
}

LaneFn lane_function(const ground::ModelParams& P) {
  const bool vs = P.velocity_states != 0, delay = P.delay_flag >= 0;
  switch (P.model) {
    case ground::kOmni: return pick<ground::kOmni>(vs, delay);
    case ground::kAckermann: return pick<ground::kAckermann>(vs, delay);
    case ground::kWheels: return pick<ground::kWheels>(vs, delay);
    default: return pick<ground::kDiffDrive>(vs, delay);
  }
}
}  // namespace

GroundDynamics::GroundDynamics(ground::Model model) : model_(model) { build(); }

const char* GroundDynamics::plugin_name() const {
  switch (model_) {
    case ground::kOmni: return "omni";
    case ground::kAckermann: return "ackermann";
    case ground::kWheels: return "diff_drive_wheels";
    default: return "diff_drive";
  }
}

void GroundDynamics::on_declare_parameters(ParameterDeclarer& p) {
  const bool wheels = model_ == ground::kWheels;
  if (!wheels) {
    p.add("vx_max", &vx_max_, 0.5).range(-100.0, 100.0).unit("m/s")
        .describe("upper bound of the forward velocity command vx (projection)");
    p.add("vx_min", &vx_min_, -0.35).range(-100.0, 100.0).unit("m/s")
        .describe("lower bound of vx; negative allows reversing (Nav2 semantics)");
  }
  if (model_ == ground::kOmni)
    p.add("vy_max", &vy_max_, 0.5).at_least(0.0).unit("m/s")
        .describe("bound of the lateral velocity command: |vy| <= vy_max");
  if (model_ == ground::kDiffDrive || model_ == ground::kOmni)
    p.add("wz_max", &wz_max_, 1.9).at_least(0.0).unit("rad/s")
        .describe("bound of the yaw rate command: |wz| <= wz_max");
  if (model_ == ground::kAckermann) {
    p.add_enum("steering", &steering_, Steering::kAngle,
               {{"angle", Steering::kAngle}, {"curvature", Steering::kCurvature}})
        .describe("second control: `angle` = steering angle steer [rad] (kappa = tan(steer) / wheelbase), "
                  "`curvature` = path curvature kappa [1/m]");
    p.add("wheelbase", &wheelbase_, 0.5).range(1e-3, 100.0).unit("m")
        .describe("distance between the axles (steering: angle)");
    p.add("min_turning_radius", &min_turning_radius_, 0.2).range(1e-3, 1e4).unit("m")
        .describe("bounds the curvature: |kappa| <= 1 / min_turning_radius, |steer| <= atan(wheelbase / "
                  "min_turning_radius)");
    p.add("allow_reverse", &allow_reverse_, true)
        .describe("false: vx >= 0 (the lower bound becomes max(vx_min, 0))");
  }
  if (wheels) {
    p.add("wheel_radius", &wheel_radius_, 1.0).range(1e-4, 100.0).unit("m").describe("wheel radius r");
    p.add("track_width", &track_width_, 1.0).range(1e-4, 100.0).unit("m")
        .describe("distance L between the wheels: theta' = r / L (wl - wr)");
    p.add("wheel_speed_min", &wheel_speed_min_, -0.35).range(-1e4, 1e4).unit("rad/s")
        .describe("lower bound of each wheel speed command wl, wr (projection)");
    p.add("wheel_speed_max", &wheel_speed_max_, 0.5).range(-1e4, 1e4).unit("rad/s")
        .describe("upper bound of each wheel speed command wl, wr (projection)");
  }
  p.add("acceleration_limits", &accel_on_, false)
      .describe("true: the reached velocities are states and follow the command within the acceleration "
                "bounds below; false: the bounds are not used");
  if (!wheels) {
    p.add("ax_max", &ax_max_, 3.0).range(1e-3, 1e3).unit("m/s^2")
        .describe("forward acceleration bound: |vx| growing (acceleration_limits)");
    p.add("ax_min", &ax_min_, -3.0).range(-1e3, -1e-3).unit("m/s^2")
        .describe("deceleration bound, negative: |vx| shrinking (acceleration_limits)");
  }
  if (model_ == ground::kOmni) {
    p.add("ay_max", &ay_max_, 3.0).range(1e-3, 1e3).unit("m/s^2")
        .describe("lateral acceleration bound: |vy| growing (acceleration_limits)");
    p.add("ay_min", &ay_min_, -3.0).range(-1e3, -1e-3).unit("m/s^2")
        .describe("lateral deceleration bound, negative: |vy| shrinking (acceleration_limits)");
  }
  if (model_ == ground::kDiffDrive || model_ == ground::kOmni)
    p.add("az_max", &az_max_, 3.5).range(1e-3, 1e3).unit("rad/s^2")
        .describe("yaw acceleration bound, both ways (acceleration_limits)");
  if (model_ == ground::kAckermann)
    p.add("steering_rate_max", &steering_rate_max_, 1.0).range(1e-3, 1e3).unit("rad/s or 1/(m s)")
        .describe("rate bound of the steering angle (steering: angle, rad/s) or curvature (curvature, "
                  "1/(m s)) (acceleration_limits)");
  if (wheels)
    p.add("wheel_accel_max", &wheel_accel_max_, 1.0).range(1e-3, 1e4).unit("rad/s^2")
        .describe("wheel acceleration bound, both ways (acceleration_limits)");
  p.add("actuator_time_constant", &tau_, 0.0).range(0.0, 60.0).unit("s")
      .describe("first-order lag of the reached velocities behind the command (0: off): "
                "v += (u - v) (1 - exp(-dt / tau)) per step");
  p.add("command_delay", &delay_, 0.0).range(0.0, 10.0).unit("s")
      .describe("time from sending a command to it acting (0: off), rounded to controller steps (at most 32); "
                "rollouts first apply the commands still in flight");
}

bool GroundDynamics::check_pair(const char* lo_name, double lo, const char* hi_name, double hi,
                                std::string* error) const {
  if (lo <= hi) return true;
  *error = fmt::format("{}: {} ({}) exceeds {} ({}); {} must not be greater than {}", plugin_name(), lo_name, lo,
                       hi_name, hi, lo_name, hi_name);
  return false;
}

bool GroundDynamics::on_validate(std::string* error) const {
  if (model_ == ground::kWheels)
    return check_pair("wheel_speed_min", wheel_speed_min_, "wheel_speed_max", wheel_speed_max_, error);
  if (!check_pair("vx_min", vx_min_, "vx_max", vx_max_, error)) return false;
  if (model_ == ground::kAckermann && !allow_reverse_ && vx_max_ < 0.0) {
    *error = fmt::format("ackermann: allow_reverse is false but vx_max ({}) is negative; raise vx_max to 0 or more "
                         "or allow reversing",
                         vx_max_);
    return false;
  }
  return true;
}

void GroundDynamics::on_init(const InitContext& ctx) {
  dt_ = ctx.dt;
  if (delay_ > 0.0) {
    if (!(ctx.dt > 0.0))
      throw PluginError(fmt::format("{}: command_delay needs the controller step dt (InitContext::dt is {})",
                                    plugin_name(), ctx.dt));
    const double steps = std::round(delay_ / ctx.dt);
    if (steps > ground::kMaxDelaySteps)
      throw PluginError(fmt::format("{}: command_delay {} s is {} controller steps of {} s; at most {} are "
                                    "supported (lower command_delay)",
                                    plugin_name(), delay_, steps, ctx.dt, ground::kMaxDelaySteps));
  }
  build();
}

void GroundDynamics::build() {
  ground::ModelParams P;
  P.model = model_;
  P.channels = model_ == ground::kOmni ? 3 : 2;
  const int m = P.channels;
  P.velocity_states = (accel_on_ || tau_ > 0.0) ? 1 : 0;
  const int steps = (delay_ > 0.0 && dt_ > 0.0) ? static_cast<int>(std::round(delay_ / dt_)) : 0;
  P.delay_steps = std::min(steps, ground::kMaxDelaySteps);
  P.delay_flag = P.delay_steps > 0 ? ground::kPoseDim + (P.velocity_states ? m : 0) : -1;
  P.steer_angle = steering_ == Steering::kAngle ? 1 : 0;
  P.inv_wheelbase = static_cast<float>(1.0 / wheelbase_);
  P.half_radius = static_cast<float>(0.5 * wheel_radius_);
  P.radius_over_track = static_cast<float>(wheel_radius_ / track_width_);
  auto acc = [&](int j, double up, double down) {
    P.acc_up[j] = accel_on_ ? static_cast<float>(up) : kInf;
    P.acc_down[j] = accel_on_ ? static_cast<float>(down) : kInf;
  };
  control_spec_.elements.clear();
  switch (model_) {
    case ground::kDiffDrive:
      control_spec_.elements = {{"vx", "m/s", "body FLU"}, {"wz", "rad/s", "body FLU"}};
      P.lo[0] = static_cast<float>(vx_min_); P.hi[0] = static_cast<float>(vx_max_);
      P.lo[1] = static_cast<float>(-wz_max_); P.hi[1] = static_cast<float>(wz_max_);
      acc(0, ax_max_, -ax_min_);
      acc(1, az_max_, az_max_);
      break;
    case ground::kOmni:
      control_spec_.elements = {{"vx", "m/s", "body FLU"}, {"vy", "m/s", "body FLU"}, {"wz", "rad/s", "body FLU"}};
      P.lo[0] = static_cast<float>(vx_min_); P.hi[0] = static_cast<float>(vx_max_);
      P.lo[1] = static_cast<float>(-vy_max_); P.hi[1] = static_cast<float>(vy_max_);
      P.lo[2] = static_cast<float>(-wz_max_); P.hi[2] = static_cast<float>(wz_max_);
      acc(0, ax_max_, -ax_min_);
      acc(1, ay_max_, -ay_min_);
      acc(2, az_max_, az_max_);
      break;
    case ground::kAckermann: {
      const bool angle = steering_ == Steering::kAngle;
      control_spec_.elements = {{"vx", "m/s", "body FLU"},
                                angle ? Element{"steer", "rad", "front wheel angle, left positive"}
                                      : Element{"kappa", "1/m", "path curvature, left positive"}};
      P.lo[0] = static_cast<float>(allow_reverse_ ? vx_min_ : std::max(vx_min_, 0.0));
      P.hi[0] = static_cast<float>(vx_max_);
      const double smax = angle ? std::atan(wheelbase_ / min_turning_radius_) : 1.0 / min_turning_radius_;
      P.lo[1] = static_cast<float>(-smax); P.hi[1] = static_cast<float>(smax);
      acc(0, ax_max_, -ax_min_);
      acc(1, steering_rate_max_, steering_rate_max_);
      break;
    }
    case ground::kWheels:
      control_spec_.elements = {{"wl", "rad/s", "left wheel speed"}, {"wr", "rad/s", "right wheel speed"}};
      for (int j = 0; j < 2; ++j) {
        P.lo[j] = static_cast<float>(wheel_speed_min_);
        P.hi[j] = static_cast<float>(wheel_speed_max_);
        acc(j, wheel_accel_max_, wheel_accel_max_);
      }
      break;
  }
  params_ = P;
  state_spec_.elements = {{"x", "m", "world ENU"}, {"y", "m", "world ENU"}, {"theta", "rad", "world yaw"}};
  if (P.velocity_states)
    for (int j = 0; j < m; ++j) {
      Element e = control_spec_.elements[static_cast<std::size_t>(j)];
      e.frame += " (reached)";
      state_spec_.elements.push_back(e);
    }
  if (P.delay_flag >= 0)
    state_spec_.elements.push_back({"delay_pending", "", "1: measured, the commands in flight not yet applied"});
  reset_observer();
}

// ---- hot path -----------------------------------------------------------------

void GroundDynamics::step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
                          const BatchView<float>& x_next) const {
  const ground::StepConstants C = ground::make_step_constants(params_, dt, tau_);
  lane_function(params_)(params_, C, in_flight_.data(), x, u, x_next);
}

void GroundDynamics::set_reference(const Reference& ref) {
  // In float from the float the device reads (DeviceReference::speed_limit): the same factor.
  speed_factor_ = ground::speed_factor(params_, static_cast<float>(ref.speed_limit));
}

void GroundDynamics::project_controls(const BatchView<float>& u) const {
  // Comparisons, not std::fmin/fmax (NaN-aware library calls stay scalar):
  // the same clamp as ground::clampf on the device.
  for (int t = 0; t < u.steps; ++t)
    for (int j = 0; j < u.dim; ++j) {
      float* p = u.at(t, j);
      float lo, hi;
      ground::limited_bounds(params_, j, speed_factor_, &lo, &hi);
      for (int k = 0; k < u.lanes; ++k) p[k] = ground::clampf(p[k], lo, hi);
    }
}

void GroundDynamics::control_bounds(float* lo, float* hi) const {
  for (int j = 0; j < params_.channels; ++j) {
    lo[j] = params_.lo[j];
    hi[j] = params_.hi[j];
  }
}

void GroundDynamics::nominal_control(float* u) const {
  for (int j = 0; j < params_.channels; ++j) u[j] = ground::clampf(0.f, params_.lo[j], params_.hi[j]);
}

void GroundDynamics::normalize_state(float* x) const {
  double a = std::remainder(static_cast<double>(x[2]), 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  x[2] = static_cast<float>(a);
}

// ---- commands in flight (control thread) ----------------------------------------

void GroundDynamics::observe(const float* x, double time, const float* u_prev) {
  (void)x;
  (void)time;
  braking_ = false;
  const int D = params_.delay_steps, m = params_.channels;
  if (D == 0) return;
  if (u_prev == nullptr) {
    reset_observer();
    return;
  }
  float* slot = ring_.data() + ring_head_ * m;  // the oldest command's slot takes the newest
  for (int j = 0; j < m; ++j) slot[j] = ground::clampf(u_prev[j], params_.lo[j], params_.hi[j]);
  ring_head_ = (ring_head_ + 1) % D;
  for (int k = 0; k < D; ++k) {
    const float* src = ring_.data() + ((ring_head_ + k) % D) * m;
    for (int j = 0; j < m; ++j) in_flight_[static_cast<std::size_t>(k * m + j)] = src[j];
  }
}

void GroundDynamics::reset_observer() {
  float u0[ground::kMaxChannels];
  nominal_control(u0);
  const int m = params_.channels;
  for (int k = 0; k < ground::kMaxDelaySteps; ++k)
    for (int j = 0; j < m; ++j) {
      ring_[static_cast<std::size_t>(k * m + j)] = u0[j];
      in_flight_[static_cast<std::size_t>(k * m + j)] = u0[j];
    }
  ring_head_ = 0;
  braking_ = false;
}

void GroundDynamics::failsafe_control(int mode, const float* x, float* u) const {
  (void)mode;  // the one mode: brake
  const int m = params_.channels;
  nominal_control(u);
  if (!params_.velocity_states || !(dt_ > 0.0)) {
    braking_ = false;
    return;  // no acceleration limits known: stop at once
  }
  // Start from the reached velocities of the estimate, then go on from the
  // last brake command while the failsafe holds (the estimate may be stale).
  if (!braking_) {
    if (x == nullptr) return;
    for (int j = 0; j < m; ++j) brake_u_[static_cast<std::size_t>(j)] = x[ground::kPoseDim + j];
    braking_ = true;
  }
  const float dt = static_cast<float>(dt_);
  for (int j = 0; j < m; ++j) {
    float& b = brake_u_[static_cast<std::size_t>(j)];
    if (model_ == ground::kAckermann && j == 1) {
      u[j] = ground::clampf(b, params_.lo[j], params_.hi[j]);  // steering held
      continue;
    }
    const float step = params_.acc_down[j] * dt;
    b = b > 0.f ? std::max(b - step, 0.f) : std::min(b + step, 0.f);
    u[j] = ground::clampf(b, params_.lo[j], params_.hi[j]);
  }
}

// ---- conversions ---------------------------------------------------------------

bool GroundDynamics::state_from_odometry(const OdometryData& odom, float* x, std::string* error) const {
  if (!finite_all(odom.position.data(), 3) || !finite_all(odom.orientation.data(), 4) ||
      !finite_all(odom.linear_velocity.data(), 3) || !finite_all(odom.angular_velocity.data(), 3)) {
    if (error) *error = fmt::format("{}: odometry holds a NaN or infinite value; state not updated", plugin_name());
    return false;
  }
  const auto& q = odom.orientation;
  const double n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (!(n2 > 1e-12)) {
    if (error)
      *error = fmt::format("{}: odometry orientation is a zero quaternion; expected a unit quaternion (x, y, z, w)",
                           plugin_name());
    return false;
  }
  Pose pose;
  pose.orientation = q;
  x[0] = static_cast<float>(odom.position[0]);
  x[1] = static_cast<float>(odom.position[1]);
  x[2] = static_cast<float>(pose.yaw());
  const double vx = odom.linear_velocity[0], vy = odom.linear_velocity[1], wz = odom.angular_velocity[2];
  if (params_.velocity_states) {
    float* v = x + ground::kPoseDim;
    switch (model_) {
      case ground::kDiffDrive:
        v[0] = static_cast<float>(vx);
        v[1] = static_cast<float>(wz);
        break;
      case ground::kOmni:
        v[0] = static_cast<float>(vx);
        v[1] = static_cast<float>(vy);
        v[2] = static_cast<float>(wz);
        break;
      case ground::kAckermann: {
        // The curvature is observable only while moving: wz / vx, else straight.
        const double kmax = 1.0 / min_turning_radius_;
        const double kappa = std::abs(vx) >= 1e-3 ? std::clamp(wz / vx, -kmax, kmax) : 0.0;
        v[0] = static_cast<float>(vx);
        v[1] = static_cast<float>(params_.steer_angle ? std::atan(kappa * wheelbase_) : kappa);
        break;
      }
      case ground::kWheels: {
        // v = r/2 (wl + wr), wz = r/L (wl - wr)
        const double sum = 2.0 * vx / wheel_radius_, diff = wz * track_width_ / wheel_radius_;
        v[0] = static_cast<float>(0.5 * (sum + diff));
        v[1] = static_cast<float>(0.5 * (sum - diff));
        break;
      }
    }
  }
  if (params_.delay_flag >= 0) x[params_.delay_flag] = 1.f;
  return true;
}

bool GroundDynamics::odometry_from_state(const float* x, OdometryData* odom, std::string* error) const {
  double xd[ground::kMaxStateDim];
  const int n = nx();
  for (int i = 0; i < n; ++i) xd[i] = x[i];
  if (!finite_all(xd, n)) {
    if (error) *error = fmt::format("{}: state holds a NaN or infinite value; no odometry produced", plugin_name());
    return false;
  }
  const Pose pose = Pose::from_yaw({xd[0], xd[1], 0.0}, xd[2]);
  odom->position = pose.position;
  odom->orientation = pose.orientation;
  odom->linear_velocity = {0.0, 0.0, 0.0};
  odom->angular_velocity = {0.0, 0.0, 0.0};
  if (params_.velocity_states) {
    const double* v = xd + ground::kPoseDim;
    switch (model_) {
      case ground::kDiffDrive:
        odom->linear_velocity[0] = v[0];
        odom->angular_velocity[2] = v[1];
        break;
      case ground::kOmni:
        odom->linear_velocity[0] = v[0];
        odom->linear_velocity[1] = v[1];
        odom->angular_velocity[2] = v[2];
        break;
      case ground::kAckermann:
        odom->linear_velocity[0] = v[0];
        odom->angular_velocity[2] = v[0] * (params_.steer_angle ? std::tan(v[1]) / wheelbase_ : v[1]);
        break;
      case ground::kWheels:
        odom->linear_velocity[0] = 0.5 * wheel_radius_ * (v[0] + v[1]);
        odom->angular_velocity[2] = wheel_radius_ / track_width_ * (v[0] - v[1]);
        break;
    }
  }
  return true;
}

bool GroundDynamics::command_to_actuators(const float* u, ActuatorsData* out, std::string* error) const {
  const int m = params_.channels;
  double ud[ground::kMaxChannels];
  for (int j = 0; j < m; ++j) ud[j] = u[j];
  if (!finite_all(ud, m)) {
    if (error) *error = fmt::format("{}: command holds a NaN or infinite value; no actuator command", plugin_name());
    return false;
  }
  out->velocity.assign(ud, ud + m);
  out->normalized.resize(static_cast<std::size_t>(m));
  for (int j = 0; j < m; ++j) {
    const double scale =
        std::max(std::abs(static_cast<double>(params_.lo[j])), std::abs(static_cast<double>(params_.hi[j])));
    out->normalized[static_cast<std::size_t>(j)] = scale > 0.0 ? ud[j] / scale : 0.0;
  }
  return true;
}

}  // namespace plugins
}  // namespace mppi
