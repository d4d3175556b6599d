#include "toy_dynamics.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

namespace {
const char* kAxis[3] = {"x", "y", "z"};

// v_world = q * v_body * q^-1 for a unit quaternion (x, y, z, w).
void rotate(const std::array<double, 4>& q, const std::array<double, 3>& v, double* out) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
  out[0] = v[0] + w * tx + (y * tz - z * ty);
  out[1] = v[1] + w * ty + (z * tx - x * tz);
  out[2] = v[2] + w * tz + (x * ty - y * tx);
}
}  // namespace

// Box clamp written with comparisons (NaN passes through), so GCC vectorises it;
// std::fmin/fmax are NaN-aware library calls and stay scalar.
static void clamp_box(const BatchView<float>& u, const float* lo, const float* hi) {
  for (int t = 0; t < u.steps; ++t)
    for (int j = 0; j < u.dim; ++j) {
      float* p = u.at(t, j);
      const float l = lo[j], h = hi[j];
      for (int k = 0; k < u.lanes; ++k) {
        const float v = p[k] < l ? l : p[k];
        p[k] = v > h ? h : v;
      }
    }
}

// ---- double integrator ---------------------------------------------------------
DoubleIntegrator::DoubleIntegrator() { build_specs(); }

void DoubleIntegrator::on_declare_parameters(ParameterDeclarer& p) {
  p.add("dims", &dims_, 2).range(1, 3).describe("number of spatial dimensions (state [p, v], 2*dims values)");
  p.add("max_accel", &max_accel_, 5.0).positive().unit("m/s^2")
      .describe("symmetric acceleration bound |a_i| <= max_accel (.inf for none)");
}

bool DoubleIntegrator::on_validate(std::string* error) const {
  if (dims_ < 1 || dims_ > 3) {
    *error = fmt::format("dims = {} must be 1, 2 or 3", dims_);
    return false;
  }
  if (!(max_accel_ > 0)) {
    *error = fmt::format("max_accel = {} must be positive", max_accel_);
    return false;
  }
  return true;
}

void DoubleIntegrator::on_init(const InitContext&) { build_specs(); }

void DoubleIntegrator::configure(int dims, double max_accel) {
  dims_ = dims;
  max_accel_ = max_accel;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  build_specs();
}

void DoubleIntegrator::build_specs() {
  state_.elements.clear();
  control_.elements.clear();
  for (int i = 0; i < dims_; ++i) state_.elements.push_back({kAxis[i], "m", "world"});
  for (int i = 0; i < dims_; ++i) state_.elements.push_back({std::string("v") + kAxis[i], "m/s", "world"});
  for (int i = 0; i < dims_; ++i) control_.elements.push_back({std::string("a") + kAxis[i], "m/s^2", "world"});
}

void DoubleIntegrator::step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
                            const BatchView<float>& xn) const {
  const int d = dims_, n = x.lanes;
  for (int i = 0; i < d; ++i) {
    const float* p = x.at(0, i);
    const float* v = x.at(0, d + i);
    const float* a = u.at(0, i);
    float* pn = xn.at(0, i);
    float* vn = xn.at(0, d + i);
    for (int l = 0; l < n; ++l) {
      pn[l] = p[l] + v[l] * dt;
      vn[l] = v[l] + a[l] * dt;
    }
  }
}

void DoubleIntegrator::control_bounds(float* lo, float* hi) const {
  const float m = std::isfinite(max_accel_) ? static_cast<float>(max_accel_)
                                            : std::numeric_limits<float>::infinity();
  for (int i = 0; i < dims_; ++i) { lo[i] = -m; hi[i] = m; }
}

void DoubleIntegrator::project_controls(const BatchView<float>& u) const {
  float lo[3], hi[3];
  control_bounds(lo, hi);
  clamp_box(u, lo, hi);
}

bool DoubleIntegrator::state_from_odometry(const OdometryData& odom, float* x, std::string*) const {
  double vw[3];
  rotate(odom.orientation, odom.linear_velocity, vw);
  for (int i = 0; i < dims_; ++i) {
    x[i] = static_cast<float>(odom.position[i]);
    x[dims_ + i] = static_cast<float>(vw[i]);
  }
  return true;
}

bool DoubleIntegrator::odometry_from_state(const float* x, OdometryData* odom, std::string*) const {
  odom->position = {0, 0, 0};
  odom->orientation = {0, 0, 0, 1};
  odom->linear_velocity = {0, 0, 0};
  odom->angular_velocity = {0, 0, 0};
  for (int i = 0; i < dims_; ++i) {
    odom->position[i] = x[i];
    odom->linear_velocity[i] = x[dims_ + i];  // identity orientation: body == world
  }
  return true;
}

bool DoubleIntegrator::declare_pose_layout(PoseLayout* out) const {
  // position in the first `dims` elements, no heading
  out->x = 0;
  out->y = dims_ > 1 ? 1 : -1;
  out->z = dims_ > 2 ? 2 : -1;
  out->yaw = -1;
  return true;
}

// ---- unicycle ----------------------------------------------------------------
Unicycle::Unicycle() {
  state_.elements = {{"x", "m", "world"}, {"y", "m", "world"}, {"theta", "rad", "world yaw"}};
  control_.elements = {{"v", "m/s", "body"}, {"omega", "rad/s", "body"}};
}

void Unicycle::on_declare_parameters(ParameterDeclarer& p) {
  p.add("max_speed", &max_speed_, 1.0).positive().unit("m/s").describe("forward speed limit");
  p.add("min_speed", &min_speed_, -1.0).unit("m/s").describe("reverse speed limit (negative)");
  p.add("max_turn_rate", &max_turn_rate_, 2.0).positive().unit("rad/s").describe("|omega| limit");
}

bool Unicycle::on_validate(std::string* error) const {
  if (min_speed_ > max_speed_) {
    *error = fmt::format("min_speed ({}) > max_speed ({}); swap them", min_speed_, max_speed_);
    return false;
  }
  return true;
}

void Unicycle::configure(double max_speed, double max_turn_rate, double min_speed) {
  max_speed_ = max_speed;
  max_turn_rate_ = max_turn_rate;
  min_speed_ = min_speed;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
}

void Unicycle::step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
                    const BatchView<float>& xn) const {
  const int n = x.lanes;
  const float *px = x.at(0, 0), *py = x.at(0, 1), *th = x.at(0, 2);
  const float *v = u.at(0, 0), *w = u.at(0, 1);
  float *nx = xn.at(0, 0), *ny = xn.at(0, 1), *nth = xn.at(0, 2);
  for (int l = 0; l < n; ++l) {
    float s, c;
    philox::sincos_2pi(th[l] * 0.159154943f, &s, &c);  // vectorisable sin/cos of theta
    nx[l] = px[l] + v[l] * c * dt;
    ny[l] = py[l] + v[l] * s * dt;
    nth[l] = th[l] + w[l] * dt;
  }
}

void Unicycle::control_bounds(float* lo, float* hi) const {
  lo[0] = static_cast<float>(min_speed_);
  hi[0] = static_cast<float>(max_speed_);
  lo[1] = static_cast<float>(-max_turn_rate_);
  hi[1] = static_cast<float>(max_turn_rate_);
}

void Unicycle::project_controls(const BatchView<float>& u) const {
  float lo[2], hi[2];
  control_bounds(lo, hi);
  clamp_box(u, lo, hi);
}

void Unicycle::normalize_state(float* x) const {
  x[2] = static_cast<float>(std::remainder(static_cast<double>(x[2]), 2.0 * M_PI));
}

bool Unicycle::state_from_odometry(const OdometryData& odom, float* x, std::string*) const {
  const auto& q = odom.orientation;
  x[0] = static_cast<float>(odom.position[0]);
  x[1] = static_cast<float>(odom.position[1]);
  x[2] = static_cast<float>(std::atan2(2 * (q[3] * q[2] + q[0] * q[1]), 1 - 2 * (q[1] * q[1] + q[2] * q[2])));
  return true;
}

bool Unicycle::odometry_from_state(const float* x, OdometryData* odom, std::string*) const {
  odom->position = {x[0], x[1], 0.0};
  odom->orientation = {0, 0, std::sin(0.5 * x[2]), std::cos(0.5 * x[2])};
  odom->linear_velocity = {0, 0, 0};
  odom->angular_velocity = {0, 0, 0};
  return true;
}

}  // namespace mppi::plugins
