// Default implementations of the plugin interfaces' virtual functions.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <fmt/format.h>

#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"

namespace mppi {

Stamp Stamp::from_seconds(double s) {
  Stamp st;
  double whole = std::floor(s);
  st.sec = static_cast<std::int32_t>(whole);
  st.nanosec = static_cast<std::uint32_t>(std::llround((s - whole) * 1e9));
  if (st.nanosec >= 1000000000u) { st.sec += 1; st.nanosec -= 1000000000u; }
  return st;
}

void Dynamics::control_bounds(float* lo, float* hi) const {
  for (int j = 0; j < nu(); ++j) {
    lo[j] = -std::numeric_limits<float>::infinity();
    hi[j] = std::numeric_limits<float>::infinity();
  }
}

void Dynamics::project_controls(const BatchView<float>& u) const {
  float lo[kMaxControlDim], hi[kMaxControlDim];
  control_bounds(lo, hi);
  for (int t = 0; t < u.steps; ++t) {
    for (int j = 0; j < u.dim; ++j) {
      float* p = u.at(t, j);
      const float l = lo[j], h = hi[j];
      for (int k = 0; k < u.lanes; ++k) p[k] = std::fmin(std::fmax(p[k], l), h);
    }
  }
}

void Dynamics::nominal_control(float* u) const {
  for (int j = 0; j < nu(); ++j) u[j] = 0.f;
}

bool Dynamics::state_from_odometry(const OdometryData&, float*, std::string* error) const {
  if (error) *error = "this dynamics plugin does not convert odometry to its state";
  return false;
}
bool Dynamics::odometry_from_state(const float*, OdometryData*, std::string* error) const {
  if (error) *error = "this dynamics plugin does not convert its state to odometry";
  return false;
}
bool Dynamics::command_to_actuators(const float*, ActuatorsData*, std::string* error) const {
  if (error) *error = "this dynamics plugin has no actuator command";
  return false;
}
bool Dynamics::command_to_wrench(const float*, WrenchData*, std::string* error) const {
  if (error) *error = "this dynamics plugin has no wrench command";
  return false;
}
double Pose::yaw() const {
  const double x = orientation[0], y = orientation[1], z = orientation[2], w = orientation[3];
  return std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

Pose Pose::from_yaw(const std::array<double, 3>& p, double yaw) {
  Pose out;
  out.position = p;
  out.orientation = {0.0, 0.0, std::sin(0.5 * yaw), std::cos(0.5 * yaw)};
  return out;
}

std::array<double, 4> unit_quaternion(double x, double y, double z, double w) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w)) return {0, 0, 0, 1};
  const double m = std::max(std::max(std::abs(x), std::abs(y)), std::max(std::abs(z), std::abs(w)));
  if (!(m > 0)) return {0, 0, 0, 1};
  x /= m, y /= m, z /= m, w /= m;
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  return {x / n, y / n, z / n, w / n};
}

bool resolve_pose_layout(const VectorSpec& state, PoseLayout* out, std::string* error) {
  auto find = [&](const char* name) {
    for (int i = 0; i < state.size(); ++i)
      if (state.elements[static_cast<std::size_t>(i)].name == name) return i;
    return -1;
  };
  PoseLayout l;
  l.x = find("x");
  l.y = find("y");
  l.z = find("z");
  for (const char* h : {"yaw", "psi", "heading"}) {
    if (l.yaw < 0) l.yaw = find(h);
  }
  if (l.yaw < 0 && l.z < 0) l.yaw = find("theta");
  if (l.x < 0 || l.y < 0 || l.yaw < 0) {
    std::string names;
    for (const auto& e : state.elements) names += (names.empty() ? "" : ", ") + e.name;
    const char* missing = (l.x < 0 || l.y < 0) ? "no elements named 'x' and 'y' (the position)"
                                                : "no heading element ('yaw', 'psi', 'heading', or 'theta' "
                                                  "in a planar state without 'z')";
    if (error)
      *error = fmt::format("the state [{}] has {}; name the elements so, or override "
                           "Dynamics::declare_pose_layout()", names, missing);
    return false;
  }
  *out = l;
  return true;
}

bool Dynamics::bind_pose_layout(std::string* error) const {
  PoseLayout l;
  if (declare_pose_layout(&l)) {
    const int n = nx();
    for (int i : {l.x, l.y, l.z, l.yaw}) {
      if (i >= n) {
        if (error) *error = fmt::format("declare_pose_layout() names state element {}, but nx = {}", i, n);
        return false;
      }
    }
    if (l.x < 0) {
      if (error) *error = "declare_pose_layout() must name at least the x element";
      return false;
    }
  } else if (!resolve_pose_layout(state_spec(), &l, error)) {
    return false;
  }
  pose_layout_ = l;
  pose_bound_ = true;
  return true;
}

const PoseLayout& Dynamics::pose_layout() const {
  if (!pose_bound_) {
    pose_bound_ = true;  // tried once; on failure the layout stays empty (pose at the origin)
    bind_pose_layout(nullptr);
  }
  return pose_layout_;
}

Pose Dynamics::pose(const float* x) const {
  const PoseLayout& l = pose_layout();
  const std::array<double, 3> p{l.x >= 0 ? x[l.x] : 0.0, l.y >= 0 ? x[l.y] : 0.0, l.z >= 0 ? x[l.z] : 0.0};
  return Pose::from_yaw(p, l.yaw >= 0 ? x[l.yaw] : 0.0);
}

void Cost::terminal_cost(const BatchView<const float>& x_final, float* out) const {
  for (int k = 0; k < x_final.lanes; ++k) out[k] = 0.f;
}

}  // namespace mppi
