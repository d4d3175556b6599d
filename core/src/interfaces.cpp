// Default implementations of the plugin interfaces' virtual functions.
#include <cmath>
#include <limits>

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
  if (error) *error = "this dynamics plugin has no actuator (rotor speed) command";
  return false;
}
bool Dynamics::command_to_wrench(const float*, WrenchData*, std::string* error) const {
  if (error) *error = "this dynamics plugin has no wrench command";
  return false;
}
void Dynamics::position(const float* x, double* p3) const {
  const int n = nx();
  for (int i = 0; i < 3; ++i) p3[i] = i < n ? x[i] : 0.0;
}

void Cost::terminal_cost(const BatchView<const float>& x_final, float* out) const {
  for (int k = 0; k < x_final.lanes; ++k) out[k] = 0.f;
}

}  // namespace mppi
