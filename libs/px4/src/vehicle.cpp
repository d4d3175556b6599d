// vehicle.cpp - see mppi/px4/vehicle.hpp.
#include "mppi/px4/vehicle.hpp"

#include <algorithm>

namespace mppi {
namespace px4 {

bool selected_setpoint(const ControlModeFlags& f, SetpointKind* kind) {
  if (f.position || f.velocity || f.acceleration || f.attitude) return false;
  if (f.body_rate) *kind = SetpointKind::kBodyRates;
  else if (f.thrust_and_torque) *kind = SetpointKind::kThrustTorque;
  else if (f.direct_actuator) *kind = SetpointKind::kActuatorMotors;
  else return false;
  return true;
}

ControlModeFlags flags_for(SetpointKind kind) {
  ControlModeFlags f;
  f.body_rate = kind == SetpointKind::kBodyRates;
  f.thrust_and_torque = kind == SetpointKind::kThrustTorque;
  f.direct_actuator = kind == SetpointKind::kActuatorMotors;
  return f;
}

void VehicleSim::on_heartbeat(double t, const ControlModeFlags& f) {
  if (have_hb_) max_gap_ = std::max(max_gap_, t - last_hb_);
  have_hb_ = true;
  last_hb_ = t;
  hb_selects_ = selected_setpoint(f, &hb_kind_);
  ++heartbeats_;
}

std::uint8_t VehicleSim::on_command(double t, std::uint32_t command, float param1, float param2) {
  switch (command) {
    case kCmdDoSetMode:
      if (!(param1 == 1.f && param2 == 6.f)) return kResultUnsupported;
      // PX4 enters Offboard only while it receives the heartbeat.
      if (!heartbeat_fresh(t)) return kResultTemporarilyRejected;
      status_.nav_state = kNavStateOffboard;
      status_.failsafe = false;
      return kResultAccepted;
    case kCmdArmDisarm:
      if (param1 == 1.f) {
        if (!status_.pre_flight_checks_pass) return kResultDenied;
        status_.arming_state = kArmingStateArmed;
      } else {
        status_.arming_state = kArmingStateDisarmed;
      }
      return kResultAccepted;
    case kCmdNavLand:
      if (!armed()) return kResultTemporarilyRejected;
      status_.nav_state = kNavStateAutoLand;
      return kResultAccepted;
    default:
      return kResultUnsupported;
  }
}

std::string VehicleSim::step(double t) {
  if (offboard() && !heartbeat_fresh(t)) {
    status_.nav_state = cfg_.loss_nav_state;
    status_.failsafe = true;
    ++losses_;
    return "offboard heartbeat lost (none for more than COM_OF_LOSS_T " + std::to_string(cfg_.offboard_loss_timeout) +
           " s): " + nav_state_name(cfg_.loss_nav_state) + ", failsafe";
  }
  return "";
}

bool VehicleSim::accepts(SetpointKind kind, double t) const {
  return armed() && offboard() && heartbeat_fresh(t) && hb_selects_ && hb_kind_ == kind;
}

}  // namespace px4
}  // namespace mppi
