// offboard.cpp - see mppi/px4/offboard.hpp.
#include "mppi/px4/offboard.hpp"

#include <utility>

namespace mppi {
namespace px4 {
namespace {
constexpr double kEps = 1e-9;
}  // namespace

bool parse_setpoint_kind(const std::string& w, SetpointKind* out) {
  if (w == "thrust_torque") *out = SetpointKind::kThrustTorque;
  else if (w == "body_rates") *out = SetpointKind::kBodyRates;
  else if (w == "actuator_motors") *out = SetpointKind::kActuatorMotors;
  else return false;
  return true;
}

bool parse_fallback(const std::string& w, Fallback* out) {
  if (w == "hover") *out = Fallback::kHover;
  else if (w == "land") *out = Fallback::kLand;
  else if (w == "stop_heartbeat") *out = Fallback::kStopHeartbeat;
  else return false;
  return true;
}

const char* setpoint_kind_name(SetpointKind k) {
  switch (k) {
    case SetpointKind::kThrustTorque: return "thrust_torque";
    case SetpointKind::kBodyRates: return "body_rates";
    case SetpointKind::kActuatorMotors: return "actuator_motors";
  }
  return "?";
}

const char* fallback_name(Fallback f) {
  switch (f) {
    case Fallback::kHover: return "hover";
    case Fallback::kLand: return "land";
    case Fallback::kStopHeartbeat: return "stop_heartbeat";
  }
  return "?";
}

std::string nav_state_name(int s) {
  static const char* const kNames[] = {
      "MANUAL", "ALTCTL", "POSCTL", "AUTO_MISSION", "AUTO_LOITER", "AUTO_RTL", "POSITION_SLOW", "FREE5", "FREE4",
      "FREE3", "ACRO", "FREE2", "DESCEND", "TERMINATION", "OFFBOARD", "STAB", "FREE1", "AUTO_TAKEOFF", "AUTO_LAND",
      "AUTO_FOLLOW_TARGET", "AUTO_PRECLAND", "ORBIT", "AUTO_VTOL_TAKEOFF"};
  if (s >= 0 && s < static_cast<int>(sizeof kNames / sizeof kNames[0])) return kNames[s];
  return "nav_state " + std::to_string(s);
}

Offboard::Offboard(const OffboardConfig& config, LogFn info, LogFn warn)
    : cfg_(config), info_(std::move(info)), warn_(std::move(warn)) {}

void Offboard::on_odometry(double t) {
  have_odom_ = true;
  last_odom_ = t;
}

void Offboard::on_status(double t, const Status& s) {
  const bool armed = s.arming_state == kArmingStateArmed;
  const bool was_armed = have_status_ && status_.arming_state == kArmingStateArmed;
  if (!have_status_ || s.arming_state != status_.arming_state || s.nav_state != status_.nav_state ||
      s.failsafe != status_.failsafe) {
    ++mode_changes_;
    const std::string what = std::string(armed ? "armed" : "disarmed") + ", " + nav_state_name(s.nav_state) +
                             (s.failsafe ? ", failsafe" : "");
    if (!have_status_) info("PX4 status: " + what);
    else
      info("PX4 mode change: " + std::string(was_armed ? "armed" : "disarmed") + ", " +
           nav_state_name(status_.nav_state) + (status_.failsafe ? ", failsafe" : "") + " -> " + what);
  }
  if (was_armed && !armed && was_in_control_) {
    ++disarmed_in_flight_;
    warn("PX4 disarmed the vehicle during the run: no more setpoints, and it is not armed again");
  }
  if (armed) ever_armed_ = true;
  status_ = s;
  have_status_ = true;
  last_status_ = t;
}

void Offboard::on_ack(std::uint32_t command, std::uint8_t result) {
  if (result == kResultAccepted || result == kResultInProgress) return;
  ++commands_refused_;
  warn("PX4 refused vehicle command " + std::to_string(command) + " (result " + std::to_string(result) + ")");
}

void Offboard::engage_fallback(double t, const std::string& why) {
  ++fallbacks_;
  fallback_active_ = true;
  if (cfg_.fallback != Fallback::kHover) latched_ = true;
  warn("fallback " + std::string(fallback_name(cfg_.fallback)) + " at t=" + std::to_string(t) + " s: " + why);
}

Decision Offboard::step(double t, bool have_command, bool command_failsafe) {
  Decision d;
  auto push = [&](std::uint32_t cmd, float p1, float p2) {
    if (d.command_count >= 2) return;
    d.commands[d.command_count++] = {cmd, p1, p2};
    ++commands_sent_;
  };
  const bool odom_valid = have_odom_ && t - last_odom_ <= cfg_.odom_timeout + kEps;
  const bool status_ok = have_status_ && t - last_status_ <= cfg_.status_timeout + kEps;
  if (have_odom_ && !odom_valid && !odom_was_stale_) ++stale_odometry_;
  odom_was_stale_ = have_odom_ && !odom_valid;
  if (have_command) last_failsafe_ = command_failsafe;
  const bool stopped = latched_ && cfg_.fallback == Fallback::kStopHeartbeat;

  if (!heartbeat_on_ && !stopped && odom_valid && status_ok) {
    heartbeat_on_ = true;
    heartbeat_since_ = t;
    info("odometry and vehicle status valid: OffboardControlMode heartbeat on (" +
         std::to_string(cfg_.heartbeat_rate) + " Hz, " + setpoint_kind_name(cfg_.setpoint) + ")");
  }
  const bool in_offboard = status_.nav_state == kNavStateOffboard && status_.arming_state == kArmingStateArmed;
  in_control_ = heartbeat_on_ && !stopped && in_offboard && status_ok && !status_.failsafe;
  if (in_control_) was_in_control_ = true;

  if (in_control_ && !latched_) {
    const bool failed = have_command ? command_failsafe : last_failsafe_;
    if (!odom_valid || failed) {
      if (!fallback_active_) {
        if (failed) ++optimizer_failures_;
        engage_fallback(t, !odom_valid ? "odometry stale (none accepted for " + std::to_string(t - last_odom_) +
                                             " s, odom_timeout " + std::to_string(cfg_.odom_timeout) + " s)"
                                       : std::string("the optimizer failed (failsafe command)"));
      }
    } else if (fallback_active_) {
      fallback_active_ = false;
      info("odometry and optimizer good again: fallback hover ends");
    }
  }
  const bool now_stopped = latched_ && cfg_.fallback == Fallback::kStopHeartbeat;
  if (now_stopped) {
    if (!stopped) warn("heartbeat stopped: PX4 leaves Offboard after COM_OF_LOSS_T and runs its failsafe");
    heartbeat_on_ = false;
    in_control_ = false;
    return d;
  }
  if (heartbeat_on_ && t - last_heartbeat_ >= 1.0 / cfg_.heartbeat_rate - kEps) {
    d.heartbeat = true;
    last_heartbeat_ = t;
    ++heartbeats_;
  }
  if (in_control_) {
    if (!fallback_active_ && have_command) {
      d.setpoint = true;
      ++setpoints_;
    } else if (fallback_active_ && cfg_.fallback == Fallback::kHover && (have_command || d.heartbeat)) {
      d.setpoint = d.fallback = true;
      ++fallback_setpoints_;
    }
  }
  if (latched_ && cfg_.fallback == Fallback::kLand && status_.arming_state == kArmingStateArmed &&
      status_.nav_state != kNavStateAutoLand && t - last_land_cmd_ >= cfg_.command_retry - kEps) {
    push(kCmdNavLand, 0.f, 0.f);
    last_land_cmd_ = t;
  }
  if (heartbeat_on_ && !latched_ && !was_in_control_ && status_ok && odom_valid &&
      t - heartbeat_since_ >= cfg_.offboard_delay - kEps) {
    if (cfg_.set_offboard && status_.nav_state != kNavStateOffboard &&
        t - last_offboard_cmd_ >= cfg_.command_retry - kEps) {
      push(kCmdDoSetMode, 1.f, 6.f);
      last_offboard_cmd_ = t;
    }
    if (cfg_.arm && !ever_armed_ && status_.arming_state != kArmingStateArmed && status_.pre_flight_checks_pass &&
        t - last_arm_cmd_ >= cfg_.command_retry - kEps) {
      push(kCmdArmDisarm, 1.f, 0.f);
      last_arm_cmd_ = t;
    }
  }
  return d;
}

}  // namespace px4
}  // namespace mppi
