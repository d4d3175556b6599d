// twist.cpp - see mppi/dds/twist.hpp.
#include "mppi/dds/twist.hpp"

#include <algorithm>
#include <cmath>

namespace mppi {
namespace dds {

bool TwistLayout::from_spec(const VectorSpec& controls, std::string* why) {
  *this = TwistLayout();
  nu = controls.size();
  for (int i = 0; i < nu; ++i) {
    const std::string& n = controls.elements[static_cast<std::size_t>(i)].name;
    if (n == "vx") vx = i;
    else if (n == "vy") vy = i;
    else if (n == "wz") wz = i;
    else if (n == "kappa") kappa = i;
    else {
      if (why)
        *why = "control '" + n + "' has no geometry_msgs/Twist form (twist commands need controls named vx, vy, wz "
               "or kappa; for ackermann use steering: curvature)";
      return false;
    }
  }
  if (vx < 0 && vy < 0 && wz < 0) {
    if (why) *why = "no control named vx, vy or wz: the dynamics has no velocity command";
    return false;
  }
  if (kappa >= 0 && vx < 0) {
    if (why) *why = "control 'kappa' without 'vx': angular.z = vx * kappa needs both";
    return false;
  }
  return true;
}

std::array<double, 6> TwistLayout::to_twist(const float* u) const {
  std::array<double, 6> t{0, 0, 0, 0, 0, 0};
  if (vx >= 0) t[0] = u[vx];
  if (vy >= 0) t[1] = u[vy];
  if (wz >= 0) t[5] = u[wz];
  else if (kappa >= 0) t[5] = static_cast<double>(u[vx]) * u[kappa];
  return t;
}

void TwistLayout::to_controls(const std::array<double, 6>& t, float* u, double* dropped) const {
  double lost = std::max({std::fabs(t[2]), std::fabs(t[3]), std::fabs(t[4])});
  if (vx >= 0) u[vx] = static_cast<float>(t[0]);
  else lost = std::max(lost, std::fabs(t[0]));
  if (vy >= 0) u[vy] = static_cast<float>(t[1]);
  else lost = std::max(lost, std::fabs(t[1]));
  if (wz >= 0) u[wz] = static_cast<float>(t[5]);
  else if (kappa >= 0) u[kappa] = std::fabs(t[0]) < 1e-6 ? 0.f : static_cast<float>(t[5] / t[0]);
  else lost = std::max(lost, std::fabs(t[5]));
  if (dropped) *dropped = lost;
}

}  // namespace dds
}  // namespace mppi
