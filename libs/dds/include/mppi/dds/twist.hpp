// mppi/dds/twist.hpp - a ground robot's control vector as a velocity command
// (geometry_msgs/Twist, what Nav2 publishes on cmd_vel) and back, by the
// controls' names (Dynamics::control_spec()): `vx`, `vy` [m/s] and `wz`
// [rad/s] are the twist's linear.x, linear.y and angular.z; `kappa` [1/m]
// (ackermann with steering: curvature) is angular.z = vx * kappa. Controls of
// other names (steering angle, wheel speeds) have no twist form: the layout
// is refused with a one-line reason naming them.
#pragma once

#include <array>
#include <string>

#include "mppi/types.hpp"

namespace mppi {
namespace dds {

/// Where each twist component sits in the control vector.
struct TwistLayout {
  int vx = -1, vy = -1, wz = -1, kappa = -1;  ///< index in u, -1: not a control
  int nu = 0;
  /// From the controls' names. False + one line naming the control that has no twist form.
  bool from_spec(const VectorSpec& controls, std::string* why);
  /// u -> (linear x, y, z, angular x, y, z).
  std::array<double, 6> to_twist(const float* u) const;
  /// (linear x, y, z, angular x, y, z) -> u (nu values). Components the
  /// model cannot follow (vy without a vy control, linear z, angular x/y)
  /// are dropped; *dropped (may be null) gets the largest of them in size.
  /// kappa = wz / vx (0 when |vx| < 1e-6).
  void to_controls(const std::array<double, 6>& twist, float* u, double* dropped = nullptr) const;
};

}  // namespace dds
}  // namespace mppi
