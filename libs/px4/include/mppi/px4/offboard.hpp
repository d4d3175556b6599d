// mppi/px4/offboard.hpp - the controller's side of PX4 Offboard control, as
// logic without DDS: when the OffboardControlMode heartbeat goes out, when a
// setpoint may go out and which one (the optimizer's or the fallback's),
// which vehicle commands (arm, Offboard, land) to send, and what PX4's
// vehicle_status and vehicle_command_ack say. The px4 transport feeds it and
// publishes what step() decides; tests drive it on simulated time.
//
// Rules (PX4's offboard.md; docs/px4.md):
//  * The heartbeat starts once the odometry is valid (a sample accepted within
//    odom_timeout) and a vehicle_status arrived within status_timeout; it goes
//    out at heartbeat_rate (on the caller's clock: simulated time in lock-step).
//  * Setpoints only while PX4 reports armed and nav_state OFFBOARD, the
//    odometry is valid and the status is fresh and without failsafe.
//  * In control, stale odometry or an optimizer failure (a failsafe command)
//    switch to the configured fallback: hover (hover thrust, no torque or
//    rates, until both are good again), land (VEHICLE_CMD_NAV_LAND, resent
//    every command_retry until PX4 reports AUTO_LAND; then hands over) or
//    stop_heartbeat (no heartbeat, no setpoint: PX4 runs its own failsafe
//    after COM_OF_LOSS_T). Land and stop_heartbeat stay until restart.
//  * Vehicle commands only when configured: Offboard (176, 1, 6) with
//    set_offboard, arm (400, 1) with arm, each after offboard_delay of
//    heartbeat and resent every command_retry while PX4 has not switched.
//    Arming is tried at most until the vehicle was armed once: a vehicle
//    disarmed during the run (by the pilot, a kill switch, a land detector)
//    is never re-armed.
//  * Every change of PX4's arming or navigation state is logged.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace mppi {
namespace px4 {

enum class SetpointKind { kThrustTorque, kBodyRates, kActuatorMotors };
enum class Fallback { kHover, kLand, kStopHeartbeat };
/// "thrust_torque" | "body_rates" | "actuator_motors"; false on another word.
bool parse_setpoint_kind(const std::string& word, SetpointKind* out);
/// "hover" | "land" | "stop_heartbeat"; false on another word.
bool parse_fallback(const std::string& word, Fallback* out);
const char* setpoint_kind_name(SetpointKind k);
const char* fallback_name(Fallback f);
/// VehicleStatus.nav_state as a word ("OFFBOARD", "AUTO_LAND", ...; "nav_state N" otherwise).
std::string nav_state_name(int nav_state);

/// PX4 constants used here (px4_msgs release/1.16).
enum : std::uint8_t { kArmingStateDisarmed = 1, kArmingStateArmed = 2 };
enum : std::uint8_t { kNavStateAutoLoiter = 4, kNavStateOffboard = 14, kNavStateAutoLand = 18 };
enum : std::uint32_t { kCmdNavLand = 21, kCmdDoSetMode = 176, kCmdArmDisarm = 400 };
enum : std::uint8_t { kResultAccepted = 0, kResultTemporarilyRejected = 1, kResultDenied = 2,
                      kResultUnsupported = 3, kResultFailed = 4, kResultInProgress = 5 };

struct OffboardConfig {
  SetpointKind setpoint = SetpointKind::kThrustTorque;
  Fallback fallback = Fallback::kHover;
  double heartbeat_rate = 10.0;  ///< [Hz] PX4 needs > 2 Hz
  double odom_timeout = 0.2;     ///< [s] no accepted odometry for this long: stale
  double status_timeout = 1.5;   ///< [s] no vehicle_status for this long: not healthy
  bool arm = false;              ///< send the arm command
  bool set_offboard = false;     ///< send the switch to Offboard
  double offboard_delay = 1.0;   ///< [s] of heartbeat before the first vehicle command
  double command_retry = 1.0;    ///< [s] between repeats of an unanswered vehicle command
};

/// The fields of VehicleStatus used here.
struct Status {
  std::uint8_t arming_state = kArmingStateDisarmed;
  std::uint8_t nav_state = 0;
  bool failsafe = false;
  bool pre_flight_checks_pass = true;
};

struct VehicleCommandOut {
  std::uint32_t command = 0;
  float param1 = 0.f, param2 = 0.f;
};

/// What to publish now.
struct Decision {
  bool heartbeat = false;  ///< OffboardControlMode (with the configured setpoint's flag)
  bool setpoint = false;   ///< a setpoint of the configured kind
  bool fallback = false;   ///< ... the fallback hover setpoint instead of the optimizer's
  int command_count = 0;   ///< vehicle commands to send, in order
  VehicleCommandOut commands[2];
};

class Offboard {
 public:
  using LogFn = std::function<void(const std::string&)>;
  explicit Offboard(const OffboardConfig& config, LogFn info = {}, LogFn warn = {});

  /// An odometry sample passed the checks (t: the caller's clock) [s].
  void on_odometry(double t);
  /// A vehicle_status sample at t [s]: logs every change of arming or navigation state.
  void on_status(double t, const Status& s);
  /// A vehicle_command_ack: a refused command is counted and logged.
  void on_ack(std::uint32_t command, std::uint8_t result);
  /// The decision at time t [s], with whether a new optimizer command is there
  /// (`have_command`) and whether it is a failsafe one.
  Decision step(double t, bool have_command, bool command_failsafe);

  bool in_control() const { return in_control_; }
  bool fallback_active() const { return fallback_active_; }
  bool latched() const { return latched_; }
  // counters
  std::uint64_t heartbeats() const { return heartbeats_; }
  std::uint64_t setpoints() const { return setpoints_; }
  std::uint64_t fallback_setpoints() const { return fallback_setpoints_; }
  std::uint64_t fallbacks() const { return fallbacks_; }
  std::uint64_t commands_sent() const { return commands_sent_; }
  std::uint64_t commands_refused() const { return commands_refused_; }
  std::uint64_t mode_changes() const { return mode_changes_; }
  std::uint64_t disarmed_in_flight() const { return disarmed_in_flight_; }
  std::uint64_t stale_odometry() const { return stale_odometry_; }
  std::uint64_t optimizer_failures() const { return optimizer_failures_; }
  const OffboardConfig& config() const { return cfg_; }

 private:
  void info(const std::string& m) const { if (info_) info_(m); }
  void warn(const std::string& m) const { if (warn_) warn_(m); }
  void engage_fallback(double t, const std::string& why);

  OffboardConfig cfg_;
  LogFn info_, warn_;
  bool have_odom_ = false, have_status_ = false;
  double last_odom_ = 0.0, last_status_ = 0.0;
  Status status_;
  bool heartbeat_on_ = false;
  double heartbeat_since_ = 0.0, last_heartbeat_ = -1e300;
  double last_offboard_cmd_ = -1e300, last_arm_cmd_ = -1e300, last_land_cmd_ = -1e300;
  bool ever_armed_ = false, was_in_control_ = false;
  bool in_control_ = false, fallback_active_ = false, latched_ = false;
  bool odom_was_stale_ = false, last_failsafe_ = false;
  std::uint64_t heartbeats_ = 0, setpoints_ = 0, fallback_setpoints_ = 0, fallbacks_ = 0, commands_sent_ = 0,
                commands_refused_ = 0, mode_changes_ = 0, disarmed_in_flight_ = 0, stale_odometry_ = 0,
                optimizer_failures_ = 0;
};

}  // namespace px4
}  // namespace mppi
