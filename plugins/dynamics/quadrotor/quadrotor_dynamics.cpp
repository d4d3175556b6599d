// The `quadrotor` dynamics plugin (see quadrotor_dynamics.hpp).
//
// Vectorisation: step() works on chunks of kChunk lanes, one branch-free loop
// over lanes that GCC vectorises (check with -fopt-info-vec-optimized on this
// file). sin/cos come from quad::fast_sincosf (a polynomial written so that
// the loop vectorises): GCC 12 leaves std::sin loops scalar without
// -ffast-math, and Eigen's packet sin/cos was measured 4x slower here because
// GCC does not inline its packet primitives.
// Use std::min/std::max and std::copysign in lane loops: std::fmin/std::fmax
// (IEEE NaN semantics) block GCC's vectoriser.
#include "quadrotor_dynamics.hpp"

#include <algorithm>
#include <cmath>


namespace mppi {
namespace plugins {

namespace {
VectorSpec make_state_spec() {
  VectorSpec s;
  s.elements = {
      {"x", "m", "world ENU"},          {"y", "m", "world ENU"},
      {"z", "m", "world ENU"},          {"phi", "rad", "ZXY Euler (roll about x_B)"},
      {"theta", "rad", "ZXY Euler (pitch about y_B)"}, {"psi", "rad", "ZXY Euler (yaw about z_B)"},
      {"vx", "m/s", "world ENU"},       {"vy", "m/s", "world ENU"},
      {"vz", "m/s", "world ENU"},       {"p", "rad/s", "body FLU"},
      {"q", "rad/s", "body FLU"},       {"r", "rad/s", "body FLU"}};
  return s;
}
VectorSpec make_control_spec() {
  VectorSpec s;
  s.elements = {{"F", "N", "body FLU (collective thrust along z_B)"},
                {"tau_x", "N m", "body FLU"},
                {"tau_y", "N m", "body FLU"},
                {"tau_z", "N m", "body FLU"}};
  return s;
}
bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

QuadrotorDynamics::QuadrotorDynamics()
    : state_spec_(make_state_spec()), control_spec_(make_control_spec()) {
  apply_members();
}

void QuadrotorDynamics::on_declare_parameters(ParameterDeclarer& p) {
  p.add("mass", &mass_, 0.716).positive().unit("kg").describe("vehicle mass of the prediction model");
  p.add("inertia", &inertia_, std::vector<double>{0.007, 0.007, 0.012})
      .size(3).positive().unit("kg m^2").describe("diagonal of the body inertia J = diag(Jxx, Jyy, Jzz)");
  p.add("arm_length", &arm_length_, 0.17).positive().unit("m")
      .describe("distance L from the centre to each rotor axis ('+' layout)");
  p.add("kF", &kF_, 8.54858e-6).positive().unit("N/(rad/s)^2")
      .describe("rotor thrust constant: F_i = kF w_i^2");
  p.add("kM", &kM_, 0.016).positive().unit("m")
      .describe("rotor moment constant: M_i = kM F_i, so tau_z = kF kM (w1^2 - w2^2 + w3^2 - w4^2)");
  p.add("max_rotor_speed", &max_rotor_speed_, 838.0).positive().unit("rad/s")
      .describe("upper rotor speed limit (clamping is done in rotor-speed space)");
  p.add("min_rotor_speed", &min_rotor_speed_, 0.0).at_least(0.0).unit("rad/s")
      .describe("lower rotor speed limit");
  p.add("gravity", &gravity_, 9.81).positive().unit("m/s^2").describe("gravitational acceleration");
  p.add("integrator", &integrator_, std::string("euler")).choices({"euler", "rk4"})
      .describe("explicit Euler (the paper, vectorised) or classical RK4 (scalar per lane)");
  p.add("disturbance_observer", &observer_on_, false)
      .describe("estimate an unmodelled external acceleration (wind, mass error) from the state stream and "
                "add it, constant over the horizon, to every rollout (offset-free MPC); off: the paper's model");
  p.add("disturbance_time_constant", &observer_tau_, 1.0).range(0.02, 60.0).unit("s")
      .describe("low-pass time constant of the observer (longer: less estimator noise, slower to follow gusts)");
  p.add("disturbance_max", &observer_max_, 5.0).range(0.0, 50.0).unit("m/s^2")
      .describe("bound on each axis of the estimated acceleration");
  p.add("disturbance_max_gap", &observer_max_gap_, 0.2).range(0.001, 10.0).unit("s")
      .describe("a longer gap between two observed states restarts the observer's residual (estimate kept)");
}

bool QuadrotorDynamics::on_validate(std::string* error) const {
  if (!(min_rotor_speed_ < max_rotor_speed_)) {
    *error = "min_rotor_speed (" + std::to_string(min_rotor_speed_) +
             ") must be below max_rotor_speed (" + std::to_string(max_rotor_speed_) + ")";
    return false;
  }
  if (inertia_.size() != 3) {
    *error = "inertia must list 3 values [Jxx, Jyy, Jzz]";
    return false;
  }
  const double hover = std::sqrt(mass_ * gravity_ / (4.0 * kF_));
  if (hover >= max_rotor_speed_) {
    *error = "the vehicle cannot hover: hover rotor speed " + std::to_string(hover) +
             " rad/s >= max_rotor_speed; check mass, kF and max_rotor_speed";
    return false;
  }
  return true;
}

void QuadrotorDynamics::on_init(const InitContext&) { apply_members(); }

void QuadrotorDynamics::apply_members() {
  quad::Params<double> p;
  p.mass = mass_;
  p.Jxx = inertia_.size() > 0 ? inertia_[0] : p.Jxx;
  p.Jyy = inertia_.size() > 1 ? inertia_[1] : p.Jyy;
  p.Jzz = inertia_.size() > 2 ? inertia_[2] : p.Jzz;
  p.arm_length = arm_length_;
  p.kF = kF_;
  p.kM = kM_;
  p.min_rotor_speed = min_rotor_speed_;
  p.max_rotor_speed = max_rotor_speed_;
  p.gravity = gravity_;
  params_d_ = p;
  params_f_ = p.cast<float>();
  consts_ = QuadConstants::from(params_f_);
  rk4_ = integrator_ == "rk4";
}

void QuadrotorDynamics::set_params(const quad::Params<double>& p, bool rk4) {
  mass_ = p.mass;
  inertia_ = {p.Jxx, p.Jyy, p.Jzz};
  arm_length_ = p.arm_length;
  kF_ = p.kF;
  kM_ = p.kM;
  min_rotor_speed_ = p.min_rotor_speed;
  max_rotor_speed_ = p.max_rotor_speed;
  gravity_ = p.gravity;
  integrator_ = rk4 ? "rk4" : "euler";
  apply_members();
}

// ---- hot path ----------------------------------------------------------------

void QuadrotorDynamics::step(const BatchView<const float>& x, const BatchView<const float>& u,
                             float dt, const BatchView<float>& x_next) const {
  if (!rk4_) {
    step_euler(x, u, dt, x_next);
    return;
  }
  float xs[quad::kStateDim], us[quad::kControlDim], xn[quad::kStateDim];
  for (int k = 0; k < x.lanes; ++k) {
    for (int i = 0; i < quad::kStateDim; ++i) xs[i] = x(0, i, k);
    for (int j = 0; j < quad::kControlDim; ++j) us[j] = u(0, j, k);
    quad::rk4_step(params_f_, xs, us, dt, xn);
    // A constant acceleration enters only the translational states (the
    // model has no drag), so adding its exact contribution is RK4-exact.
    for (int a = 0; a < 3; ++a) {
      xn[quad::kX + a] += 0.5f * ext_[a] * dt * dt;
      xn[quad::kVx + a] += ext_[a] * dt;
    }
    for (int i = 0; i < quad::kStateDim; ++i) x_next(0, i, k) = xn[i];
  }
}

// ---- disturbance observer (control thread, once per cycle) --------------------

void QuadrotorDynamics::observe(const float* x, double time, const float* u_prev) {
  if (!observer_on_) return;
  const double gap = time - obs_time_;
  if (obs_have_ && u_prev != nullptr && gap > 0.0 && gap <= observer_max_gap_) {
    // Velocity predicted from the previous state under the previous command and
    // the current estimate; the residual is what the model misses.
    const quad::Params<double>& P = params_d_;
    double xd[quad::kStateDim], ud[quad::kControlDim], dx[quad::kStateDim];
    for (int i = 0; i < quad::kStateDim; ++i) xd[i] = obs_x_[i];
    for (int j = 0; j < quad::kControlDim; ++j) ud[j] = u_prev[j];
    quad::clamp_wrench(P, ud);
    quad::state_derivative(P, xd, ud, dx);
    const double alpha = gap / (observer_tau_ + gap);
    for (int a = 0; a < 3; ++a) {
      const double v_pred = xd[quad::kVx + a] + gap * (dx[quad::kVx + a] + ext_d_[a]);
      const double resid = (static_cast<double>(x[quad::kVx + a]) - v_pred) / gap;
      if (std::isfinite(resid)) {
        ext_d_[a] = std::clamp(ext_d_[a] + alpha * resid, -observer_max_, observer_max_);
        ext_[a] = static_cast<float>(ext_d_[a]);
      }
    }
  }
  for (int i = 0; i < quad::kStateDim; ++i) obs_x_[i] = x[i];
  obs_time_ = time;
  obs_have_ = true;
}

void QuadrotorDynamics::reset_observer() {
  obs_have_ = false;
  for (int a = 0; a < 3; ++a) {
    ext_d_[a] = 0.0;
    ext_[a] = 0.f;
  }
}

void QuadrotorDynamics::set_disturbance(const double* a) {
  for (int i = 0; i < 3; ++i) {
    ext_d_[i] = a[i];
    ext_[i] = static_cast<float>(a[i]);
  }
}

// Lane loops are compiled twice, for baseline x86-64 (SSE2) and for AVX2, and
// picked at load time (GCC function multi-versioning through an ifunc): the
// binary stays portable (no -march=native) and uses 8-wide vectors where the
// CPU has them. Neither clone enables FMA, and the build uses
// -ffp-contract=off (ISO C++), so both give bit-identical results.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(MPPI_NO_CLONES)
#define MPPI_QUAD_CLONES __attribute__((noinline, target_clones("avx2", "default")))
#else
#define MPPI_QUAD_CLONES __attribute__((noinline))
#endif

namespace {
struct EulerConsts {
  float dt;
  QuadStepConstants s;
  float ex, ey, ez;  // external acceleration (observer), world frame; 0 when off
};

// One explicit Euler step of n lanes. Every array is its own parameter so that
// __restrict applies (GCC ignores it on block-scope pointers and then gives up
// on the ~30 streams of the loop).
MPPI_QUAD_CLONES void euler_lanes(
    int n, const EulerConsts c, const float* __restrict px, const float* __restrict py,
    const float* __restrict pz, const float* __restrict pphi, const float* __restrict pth,
    const float* __restrict pps, const float* __restrict pvx, const float* __restrict pvy,
    const float* __restrict pvz, const float* __restrict pp, const float* __restrict pq,
    const float* __restrict pr, const float* __restrict uF, const float* __restrict utx,
    const float* __restrict uty, const float* __restrict utz, float* __restrict ox,
    float* __restrict oy, float* __restrict oz, float* __restrict ophi, float* __restrict oth,
    float* __restrict ops, float* __restrict ovx, float* __restrict ovy, float* __restrict ovz,
    float* __restrict op, float* __restrict oq, float* __restrict orr) {
  const float dt = c.dt;
  for (int k = 0; k < n; ++k) {
    const float p = pp[k], q = pq[k], r = pr[k];
    const float vx = pvx[k], vy = pvy[k], vz = pvz[k];
    float sf, cf, st, ct, ss, cs;
    quad::fast_sincosf(pphi[k], &sf, &cf);
    quad::fast_sincosf(pth[k], &st, &ct);
    quad::fast_sincosf(pps[k], &ss, &cs);
    // Keep T^-1 finite at |phi| = pi/2 (the cost's attitude limit rejects it anyway).
    const float cf_safe = std::copysign(std::max(std::fabs(cf), 1e-4f), cf);
    const float dpsi = (ct * r - st * p) / cf_safe;
    const float dphi = ct * p + st * r;
    const float dth = q - sf * dpsi;
    const float am = uF[k] * c.s.inv_m;
    const float ax = am * (cs * st + ct * sf * ss) + c.ex;
    const float ay = am * (ss * st - cs * ct * sf) + c.ey;
    const float az = (am * (cf * ct) - c.s.g) + c.ez;
    const float dp = (utx[k] + c.s.jyz * q * r) * c.s.inv_jx;
    const float dq = (uty[k] + c.s.jzx * r * p) * c.s.inv_jy;
    const float dr = (utz[k] + c.s.jxy * p * q) * c.s.inv_jz;
    ox[k] = px[k] + dt * vx;
    oy[k] = py[k] + dt * vy;
    oz[k] = pz[k] + dt * vz;
    ophi[k] = pphi[k] + dt * dphi;
    oth[k] = pth[k] + dt * dth;
    ops[k] = pps[k] + dt * dpsi;
    ovx[k] = vx + dt * ax;
    ovy[k] = vy + dt * ay;
    ovz[k] = vz + dt * az;
    op[k] = p + dt * dp;
    oq[k] = q + dt * dq;
    orr[k] = r + dt * dr;
  }
}
}  // namespace

void QuadrotorDynamics::step_euler(const BatchView<const float>& x, const BatchView<const float>& u,
                                   float dt, const BatchView<float>& x_next) const {
  EulerConsts c;
  c.dt = dt;
  c.s = consts_.step;
  c.ex = ext_[0];
  c.ey = ext_[1];
  c.ez = ext_[2];
  for (int l0 = 0; l0 < x.lanes; l0 += kChunk) {
    const int n = std::min(kChunk, x.lanes - l0);
    auto X = [&](int i) { return x.at(0, i) + l0; };
    auto U = [&](int j) { return u.at(0, j) + l0; };
    auto O = [&](int i) { return x_next.at(0, i) + l0; };
    euler_lanes(n, c, X(0), X(1), X(2), X(3), X(4), X(5), X(6), X(7), X(8), X(9), X(10), X(11),
                U(0), U(1), U(2), U(3), O(0), O(1), O(2), O(3), O(4),
                O(5), O(6), O(7), O(8), O(9), O(10), O(11));
  }
}

namespace {
// Rotor-space clamp of n lanes of one step (see quad::clamp_wrench).
MPPI_QUAD_CLONES void clamp_lanes(int n, const QuadProjectionConstants c, float* __restrict F,
                                  float* __restrict tx, float* __restrict ty,
                                  float* __restrict tz) {
  for (int k = 0; k < n; ++k) {
    const float a = F[k] * c.inv_kf, b = tx[k] * c.inv_kfl, cc = ty[k] * c.inv_kfl,
                d = tz[k] * c.inv_kfm;
    const float s13 = 0.5f * (a + d), s24 = 0.5f * (a - d);
    const float s1 = std::min(std::max(0.5f * (s13 - cc), c.s_lo), c.s_hi);
    const float s3 = std::min(std::max(0.5f * (s13 + cc), c.s_lo), c.s_hi);
    const float s2 = std::min(std::max(0.5f * (s24 + b), c.s_lo), c.s_hi);
    const float s4 = std::min(std::max(0.5f * (s24 - b), c.s_lo), c.s_hi);
    F[k] = c.kf * ((s1 + s2) + (s3 + s4));
    tx[k] = c.kfl * (s2 - s4);
    ty[k] = c.kfl * (s3 - s1);
    tz[k] = c.kfm * ((s1 - s2) + (s3 - s4));
  }
}
}  // namespace

void QuadrotorDynamics::project_controls(const BatchView<float>& u) const {
  const QuadProjectionConstants& c = consts_.projection;
  for (int t = 0; t < u.steps; ++t)
    clamp_lanes(u.lanes, c, u.at(t, quad::kF), u.at(t, quad::kTauX), u.at(t, quad::kTauY),
                u.at(t, quad::kTauZ));
}

void QuadrotorDynamics::control_bounds(float* lo, float* hi) const {
  quad::wrench_box(params_f_, lo, hi);
}

void QuadrotorDynamics::nominal_control(float* u) const {
  u[quad::kF] = static_cast<float>(params_d_.hover_thrust());
  u[quad::kTauX] = u[quad::kTauY] = u[quad::kTauZ] = 0.f;
}

std::vector<std::string> QuadrotorDynamics::failsafe_modes() const { return {"hover", "land"}; }

void QuadrotorDynamics::failsafe_control(int mode, const float* x, float* u) const {
  (void)x;
  nominal_control(u);                          // hover: the hover thrust, no torque
  if (mode == kFailsafeLand) u[quad::kF] *= 0.95f;  // land: a gentle descent below the hover thrust
}

void QuadrotorDynamics::normalize_state(float* x) const {
  x[quad::kPsi] = quad::wrap_angle(x[quad::kPsi]);
}

// ---- conversions ---------------------------------------------------------------

bool QuadrotorDynamics::state_from_odometry(const OdometryData& odom, float* x,
                                            std::string* error) const {
  if (!finite_all(odom.position.data(), 3) || !finite_all(odom.orientation.data(), 4) ||
      !finite_all(odom.linear_velocity.data(), 3) || !finite_all(odom.angular_velocity.data(), 3)) {
    if (error) *error = "odometry holds a NaN or infinite value; state not updated";
    return false;
  }
  const auto& o = odom.orientation;
  const double n2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] + o[3] * o[3];
  if (!(n2 > 1e-12)) {
    if (error) *error = "odometry orientation is a zero quaternion; expected a unit quaternion (x, y, z, w)";
    return false;
  }
  double R[9];
  quad::rotation_from_quaternion(o.data(), R);
  double phi, theta, psi;
  quad::euler_zxy_from_rotation(R, &phi, &theta, &psi);
  const auto& vb = odom.linear_velocity;
  double vw[3];
  for (int r = 0; r < 3; ++r) vw[r] = R[3 * r] * vb[0] + R[3 * r + 1] * vb[1] + R[3 * r + 2] * vb[2];
  x[quad::kX] = static_cast<float>(odom.position[0]);
  x[quad::kY] = static_cast<float>(odom.position[1]);
  x[quad::kZ] = static_cast<float>(odom.position[2]);
  x[quad::kPhi] = static_cast<float>(phi);
  x[quad::kTheta] = static_cast<float>(theta);
  x[quad::kPsi] = static_cast<float>(psi);
  x[quad::kVx] = static_cast<float>(vw[0]);
  x[quad::kVy] = static_cast<float>(vw[1]);
  x[quad::kVz] = static_cast<float>(vw[2]);
  x[quad::kP] = static_cast<float>(odom.angular_velocity[0]);
  x[quad::kQ] = static_cast<float>(odom.angular_velocity[1]);
  x[quad::kR] = static_cast<float>(odom.angular_velocity[2]);
  return true;
}

bool QuadrotorDynamics::odometry_from_state(const float* x, OdometryData* odom,
                                            std::string* error) const {
  double xd[quad::kStateDim];
  for (int i = 0; i < quad::kStateDim; ++i) xd[i] = x[i];
  if (!finite_all(xd, quad::kStateDim)) {
    if (error) *error = "state holds a NaN or infinite value; no odometry produced";
    return false;
  }
  double R[9];
  quad::rotation_zxy(xd[quad::kPhi], xd[quad::kTheta], xd[quad::kPsi], R);
  quad::quaternion_from_rotation(R, odom->orientation.data());
  for (int i = 0; i < 3; ++i) odom->position[i] = xd[quad::kX + i];
  const double* vw = xd + quad::kVx;
  for (int c = 0; c < 3; ++c)  // v_body = R^T v_world
    odom->linear_velocity[c] = R[c] * vw[0] + R[3 + c] * vw[1] + R[6 + c] * vw[2];
  for (int i = 0; i < 3; ++i) odom->angular_velocity[i] = xd[quad::kP + i];
  return true;
}

bool QuadrotorDynamics::command_to_actuators(const float* u, ActuatorsData* out,
                                             std::string* error) const {
  double ud[4] = {u[0], u[1], u[2], u[3]};
  if (!finite_all(ud, 4)) {
    if (error) *error = "command holds a NaN or infinite value; no rotor speeds produced";
    return false;
  }
  double w[4];
  quad::rotor_speeds_from_wrench(params_d_, ud, w);
  out->velocity.assign(w, w + 4);
  out->normalized.resize(4);
  for (int i = 0; i < 4; ++i) out->normalized[i] = w[i] / params_d_.max_rotor_speed;
  return true;
}

bool QuadrotorDynamics::command_to_wrench(const float* u, WrenchData* out, std::string* error) const {
  double ud[4] = {u[0], u[1], u[2], u[3]};
  if (!finite_all(ud, 4)) {
    if (error) *error = "command holds a NaN or infinite value; no wrench produced";
    return false;
  }
  out->force = {0.0, 0.0, ud[0]};
  out->torque = {ud[1], ud[2], ud[3]};
  return true;
}

}  // namespace plugins
}  // namespace mppi
