// mppi/px4/vehicle.hpp - the PX4 side of Offboard control as mppi_sim --px4
// plays it, as logic without DDS: arming and navigation state, the
// OffboardControlMode heartbeat check, which setpoints are taken, and the
// answers to vehicle commands. What it follows of PX4 (offboard.md, the
// commander): Offboard is entered (VEHICLE_CMD_DO_SET_MODE 1, 6) only while
// the heartbeat is arriving; without it for offboard_loss_timeout
// (COM_OF_LOSS_T) the vehicle leaves Offboard for the loss mode and reports
// failsafe; the first true flag of the heartbeat (position > velocity >
// acceleration > attitude > body_rate > thrust_and_torque > direct_actuator)
// selects the one setpoint stream that is used; setpoints count only while
// armed, in Offboard and with a fresh heartbeat.
#pragma once

#include <cstdint>
#include <string>

#include "mppi/px4/offboard.hpp"

namespace mppi {
namespace px4 {

/// OffboardControlMode's flags.
struct ControlModeFlags {
  bool position = false, velocity = false, acceleration = false, attitude = false, body_rate = false,
       thrust_and_torque = false, direct_actuator = false;
};
/// The setpoint stream the flags select; false when the first true flag is
/// one the simulator does not fly (position .. attitude) or none is set.
bool selected_setpoint(const ControlModeFlags& f, SetpointKind* kind);
/// The flags a controller sends for `kind` (only that one true).
ControlModeFlags flags_for(SetpointKind kind);

struct VehicleConfig {
  double offboard_loss_timeout = 1.0;               ///< COM_OF_LOSS_T [s]
  std::uint8_t loss_nav_state = kNavStateAutoLoiter;  ///< where a heartbeat loss goes (COM_OBL_RC_ACT: hold)
  std::uint8_t start_nav_state = kNavStateAutoLoiter;
  bool start_armed = false;
};

class VehicleSim {
 public:
  explicit VehicleSim(const VehicleConfig& config) : cfg_(config) {
    status_.nav_state = config.start_nav_state;
    status_.arming_state = config.start_armed ? kArmingStateArmed : kArmingStateDisarmed;
  }
  void on_heartbeat(double t, const ControlModeFlags& f);
  /// A vehicle command at t; the result for its ack (kResult*).
  std::uint8_t on_command(double t, std::uint32_t command, float param1, float param2);
  /// Advance to t: the heartbeat-loss check. Returns a line when the mode changed ("" otherwise).
  std::string step(double t);
  /// Whether a setpoint of `kind` received at t is used.
  bool accepts(SetpointKind kind, double t) const;
  bool heartbeat_fresh(double t) const { return have_hb_ && t - last_hb_ <= cfg_.offboard_loss_timeout + 1e-9; }
  const Status& status() const { return status_; }
  bool offboard() const { return status_.nav_state == kNavStateOffboard; }
  bool armed() const { return status_.arming_state == kArmingStateArmed; }
  std::uint64_t heartbeats() const { return heartbeats_; }
  std::uint64_t offboard_losses() const { return losses_; }
  /// Heartbeat intervals seen (simulated time): the longest [s].
  double max_heartbeat_gap() const { return max_gap_; }

 private:
  VehicleConfig cfg_;
  Status status_;
  bool have_hb_ = false, hb_selects_ = false;
  SetpointKind hb_kind_ = SetpointKind::kThrustTorque;
  double last_hb_ = 0.0, max_gap_ = 0.0;
  std::uint64_t heartbeats_ = 0, losses_ = 0;
};

}  // namespace px4
}  // namespace mppi
