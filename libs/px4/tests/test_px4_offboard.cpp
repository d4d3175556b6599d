// The Offboard logic of both sides on simulated time: heartbeat rate, the
// setpoint gate, each fallback, vehicle commands only when configured, a
// vehicle disarmed mid-run, mode-change logging; and the PX4 side's
// heartbeat check (Offboard refused without it, left after COM_OF_LOSS_T).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "mppi/px4/offboard.hpp"
#include "mppi/px4/vehicle.hpp"

using namespace mppi::px4;

namespace {
constexpr double kDt = 0.02;  // 50 Hz control

struct Log {
  std::vector<std::string> info, warn;
  Offboard::LogFn i() { return [this](const std::string& m) { info.push_back(m); }; }
  Offboard::LogFn w() { return [this](const std::string& m) { warn.push_back(m); }; }
  bool has(const std::vector<std::string>& v, const std::string& s) const {
    for (const auto& m : v)
      if (m.find(s) != std::string::npos) return true;
    return false;
  }
};

Status offboard_armed() {
  Status s;
  s.arming_state = kArmingStateArmed;
  s.nav_state = kNavStateOffboard;
  return s;
}

// The controller's logic against the vehicle's, stepped together at 50 Hz:
// odometry every step, vehicle_status at 5 Hz, commands answered at once.
struct Loop {
  Log log;
  Offboard ctl;
  VehicleSim veh;
  double t = 0.0;
  int steps = 0;
  bool odometry = true, optimizer_ok = true;
  std::vector<double> heartbeat_times;
  std::vector<std::uint32_t> commands;
  int setpoints_taken = 0, setpoints_refused = 0, fallback_setpoints = 0;
  Loop(const OffboardConfig& c, const VehicleConfig& v = {}) : ctl(c, log.i(), log.w()), veh(v) {}
  void run_until(double t_end) {
    while (t < t_end - 1e-9) {
      veh.step(t);
      if (steps % 10 == 0) ctl.on_status(t, veh.status());
      if (odometry) ctl.on_odometry(t);
      const Decision d = ctl.step(t, true, !optimizer_ok);
      if (d.heartbeat) {
        heartbeat_times.push_back(t);
        veh.on_heartbeat(t, flags_for(ctl.config().setpoint));
      }
      for (int k = 0; k < d.command_count; ++k) {
        commands.push_back(d.commands[k].command);
        ctl.on_ack(d.commands[k].command, veh.on_command(t, d.commands[k].command, d.commands[k].param1,
                                                         d.commands[k].param2));
      }
      if (d.setpoint) {
        if (d.fallback) ++fallback_setpoints;
        if (veh.accepts(ctl.config().setpoint, t)) ++setpoints_taken;
        else ++setpoints_refused;
      }
      ++steps;
      t = steps * kDt;
    }
  }
};

OffboardConfig auto_config() {
  OffboardConfig c;
  c.arm = true;
  c.set_offboard = true;
  return c;
}
}  // namespace

TEST(Px4Offboard, HeartbeatRateInSimulatedTime) {
  for (double rate : {10.0, 20.0, 3.0}) {
    OffboardConfig c = auto_config();
    c.heartbeat_rate = rate;
    Loop l(c);
    l.run_until(20.0);
    ASSERT_GT(l.heartbeat_times.size(), 10u);
    // Intervals: the rate rounded up to whole control steps, never longer; PX4's > 2 Hz held.
    const double want = std::ceil(1.0 / rate / kDt - 1e-9) * kDt;
    for (std::size_t i = 1; i < l.heartbeat_times.size(); ++i)
      EXPECT_NEAR(l.heartbeat_times[i] - l.heartbeat_times[i - 1], want, 1e-9) << "rate " << rate << " at " << i;
    EXPECT_LT(l.veh.max_heartbeat_gap(), 0.5);
    const double span = l.heartbeat_times.back() - l.heartbeat_times.front();
    EXPECT_NEAR((l.heartbeat_times.size() - 1) / span, 1.0 / want, 1e-6);
  }
}

TEST(Px4Offboard, ArmAndOffboardSequenceThenSetpoints) {
  Loop l(auto_config());
  l.run_until(0.98);  // the heartbeat is on, offboard_delay (1 s) not yet over
  EXPECT_TRUE(l.commands.empty());
  EXPECT_FALSE(l.veh.armed());
  EXPECT_EQ(l.setpoints_taken + l.setpoints_refused, 0) << "no setpoint before Offboard";
  l.run_until(3.0);
  ASSERT_GE(l.commands.size(), 2u);
  EXPECT_EQ(l.commands[0], kCmdDoSetMode);
  EXPECT_EQ(l.commands[1], kCmdArmDisarm);
  EXPECT_TRUE(l.veh.armed());
  EXPECT_TRUE(l.veh.offboard());
  EXPECT_TRUE(l.ctl.in_control());
  EXPECT_GT(l.setpoints_taken, 80);
  EXPECT_EQ(l.setpoints_refused, 0);
  EXPECT_EQ(l.ctl.commands_refused(), 0u);
  // Every mode change logged: the first status, then armed + OFFBOARD.
  EXPECT_TRUE(l.log.has(l.log.info, "PX4 status: disarmed, AUTO_LOITER"));
  EXPECT_TRUE(l.log.has(l.log.info, "-> armed, OFFBOARD"));
  EXPECT_GE(l.ctl.mode_changes(), 2u);
}

TEST(Px4Offboard, NeverArmsOrSwitchesUnlessConfigured) {
  OffboardConfig c;  // arm and set_offboard off
  Loop l(c);
  l.run_until(10.0);
  EXPECT_TRUE(l.commands.empty());
  EXPECT_FALSE(l.veh.armed());
  EXPECT_EQ(l.setpoints_taken + l.setpoints_refused, 0);
  EXPECT_GT(l.heartbeat_times.size(), 90u);  // the heartbeat streams so that a pilot can switch to Offboard
  // The pilot arms and switches: setpoints start.
  l.veh.on_command(l.t, kCmdDoSetMode, 1, 6);
  l.veh.on_command(l.t, kCmdArmDisarm, 1, 0);
  l.run_until(11.0);
  EXPECT_TRUE(l.commands.empty());
  EXPECT_GT(l.setpoints_taken, 40);
}

TEST(Px4Offboard, NoHeartbeatBeforeValidOdometryAndStatus) {
  Log log;
  Offboard o(auto_config(), log.i(), log.w());
  for (int i = 0; i < 100; ++i) {
    const Decision d = o.step(i * kDt, true, false);
    EXPECT_FALSE(d.heartbeat || d.setpoint || d.command_count) << i;
  }
  o.on_odometry(2.0);  // odometry alone is not enough
  EXPECT_FALSE(o.step(2.0, true, false).heartbeat);
  o.on_status(2.0, offboard_armed());
  EXPECT_TRUE(o.step(2.0, true, false).heartbeat);
  // Status stale (status_timeout 1.5 s): armed + OFFBOARD no longer counts, no setpoint.
  for (double t = 2.02; t < 4.0; t += kDt) o.on_odometry(t);
  const Decision d = o.step(4.0, true, false);
  EXPECT_FALSE(d.setpoint);
  EXPECT_FALSE(o.in_control());
}

TEST(Px4Offboard, StaleOdometryHoverFallbackAndRecovery) {
  OffboardConfig c = auto_config();
  c.fallback = Fallback::kHover;
  Loop l(c);
  l.run_until(3.0);
  ASSERT_TRUE(l.ctl.in_control());
  const int before = l.setpoints_taken;
  l.odometry = false;
  l.run_until(3.5);
  EXPECT_TRUE(l.ctl.fallback_active());
  EXPECT_EQ(l.ctl.fallbacks(), 1u);
  EXPECT_EQ(l.ctl.stale_odometry(), 1u);
  // Up to odom_timeout (0.2 s) the optimizer's setpoints, then hover setpoints, all taken by PX4.
  EXPECT_GE(l.fallback_setpoints, 14);
  EXPECT_EQ(l.setpoints_taken - before, 25);
  EXPECT_TRUE(l.log.has(l.log.warn, "fallback hover"));
  EXPECT_TRUE(l.log.has(l.log.warn, "odometry stale"));
  l.odometry = true;
  l.run_until(4.0);
  EXPECT_FALSE(l.ctl.fallback_active());
  EXPECT_TRUE(l.log.has(l.log.info, "fallback hover ends"));
}

TEST(Px4Offboard, OptimizerFailureLandFallback) {
  OffboardConfig c = auto_config();
  c.fallback = Fallback::kLand;
  Loop l(c);
  l.run_until(3.0);
  ASSERT_TRUE(l.ctl.in_control());
  const std::size_t n_cmd = l.commands.size();
  const int taken = l.setpoints_taken;
  l.optimizer_ok = false;
  l.run_until(3.2);
  ASSERT_GT(l.commands.size(), n_cmd);
  EXPECT_EQ(l.commands[n_cmd], kCmdNavLand);
  EXPECT_EQ(l.veh.status().nav_state, kNavStateAutoLand);
  EXPECT_EQ(l.ctl.optimizer_failures(), 1u);
  EXPECT_TRUE(l.ctl.latched());
  // No setpoint after the failure, and land is final: good commands again do not retake control.
  EXPECT_EQ(l.setpoints_taken, taken);
  l.optimizer_ok = true;
  l.run_until(6.0);
  EXPECT_EQ(l.setpoints_taken, taken);
  EXPECT_EQ(l.veh.status().nav_state, kNavStateAutoLand);
  EXPECT_EQ(l.commands.size(), n_cmd + 1) << "land sent once (PX4 switched at once)";
}

TEST(Px4Offboard, StopHeartbeatFallbackHandsOverToPx4Failsafe) {
  OffboardConfig c = auto_config();
  c.fallback = Fallback::kStopHeartbeat;
  VehicleConfig v;
  v.offboard_loss_timeout = 1.0;
  Loop l(c, v);
  l.run_until(3.0);
  ASSERT_TRUE(l.veh.offboard());
  const std::size_t hb = l.heartbeat_times.size();
  l.odometry = false;
  l.run_until(3.3);
  const std::size_t hb_stop = l.heartbeat_times.size();
  EXPECT_LE(hb_stop - hb, 3u);  // heartbeats until the odometry went stale (0.2 s at 10 Hz)
  l.run_until(5.0);
  EXPECT_EQ(l.heartbeat_times.size(), hb_stop);
  // PX4 side: heartbeat lost for COM_OF_LOSS_T -> out of Offboard, failsafe.
  EXPECT_FALSE(l.veh.offboard());
  EXPECT_TRUE(l.veh.status().failsafe);
  EXPECT_EQ(l.veh.offboard_losses(), 1u);
  EXPECT_TRUE(l.log.has(l.log.warn, "heartbeat stopped"));
  // The controller does not try to switch back into Offboard when odometry returns.
  const std::size_t n_cmd = l.commands.size();
  l.odometry = true;
  l.run_until(8.0);
  EXPECT_EQ(l.commands.size(), n_cmd);
  EXPECT_EQ(l.heartbeat_times.size(), hb_stop);
}

TEST(Px4Offboard, DisarmedMidRunIsNotRearmed) {
  Loop l(auto_config());
  l.run_until(3.0);
  ASSERT_TRUE(l.ctl.in_control());
  l.veh.on_command(l.t, kCmdArmDisarm, 0, 0);  // the pilot's kill switch
  const int taken = l.setpoints_taken;
  const std::size_t n_cmd = l.commands.size();
  l.run_until(8.0);
  EXPECT_FALSE(l.veh.armed());
  EXPECT_EQ(l.ctl.disarmed_in_flight(), 1u);
  EXPECT_EQ(l.commands.size(), n_cmd) << "no arm command after a disarm";
  EXPECT_LE(l.setpoints_taken - taken, 10);  // until the next vehicle_status (5 Hz) said so
  EXPECT_FALSE(l.ctl.in_control());
  EXPECT_TRUE(l.log.has(l.log.warn, "disarmed the vehicle during the run"));
  EXPECT_TRUE(l.log.has(l.log.info, "armed, OFFBOARD -> disarmed, OFFBOARD"));
}

TEST(Px4Offboard, FailsafeStatusStopsSetpoints) {
  Log log;
  Offboard o(auto_config(), log.i(), log.w());
  Status s = offboard_armed();
  o.on_odometry(0.0);
  o.on_status(0.0, s);
  EXPECT_TRUE(o.step(0.0, true, false).setpoint);
  s.failsafe = true;
  o.on_odometry(0.02);
  o.on_status(0.02, s);
  EXPECT_FALSE(o.step(0.02, true, false).setpoint);
  EXPECT_TRUE(log.has(log.info, "-> armed, OFFBOARD, failsafe"));
}

TEST(Px4Vehicle, OffboardNeedsHeartbeatAndSelectsOneStream) {
  VehicleSim v(VehicleConfig{});
  EXPECT_EQ(v.on_command(0.0, kCmdDoSetMode, 1, 6), kResultTemporarilyRejected);
  EXPECT_EQ(v.on_command(0.0, kCmdArmDisarm, 1, 0), kResultAccepted);
  v.on_heartbeat(0.1, flags_for(SetpointKind::kThrustTorque));
  EXPECT_FALSE(v.accepts(SetpointKind::kThrustTorque, 0.1)) << "not yet in Offboard";
  EXPECT_EQ(v.on_command(0.1, kCmdDoSetMode, 1, 6), kResultAccepted);
  EXPECT_TRUE(v.accepts(SetpointKind::kThrustTorque, 0.1));
  EXPECT_FALSE(v.accepts(SetpointKind::kBodyRates, 0.1));
  // The first true flag decides: body_rate outranks thrust_and_torque; position is not flown here.
  ControlModeFlags f = flags_for(SetpointKind::kThrustTorque);
  f.body_rate = true;
  v.on_heartbeat(0.2, f);
  EXPECT_TRUE(v.accepts(SetpointKind::kBodyRates, 0.2));
  EXPECT_FALSE(v.accepts(SetpointKind::kThrustTorque, 0.2));
  f.position = true;
  v.on_heartbeat(0.3, f);
  EXPECT_FALSE(v.accepts(SetpointKind::kBodyRates, 0.3));
  // No heartbeat for COM_OF_LOSS_T: setpoints refused, then Offboard left.
  v.on_heartbeat(0.4, flags_for(SetpointKind::kActuatorMotors));
  EXPECT_TRUE(v.accepts(SetpointKind::kActuatorMotors, 1.4));
  EXPECT_FALSE(v.accepts(SetpointKind::kActuatorMotors, 1.41));
  EXPECT_EQ(v.step(1.3), "");
  EXPECT_NE(v.step(1.5).find("heartbeat lost"), std::string::npos);
  EXPECT_EQ(v.status().nav_state, kNavStateAutoLoiter);
  EXPECT_EQ(v.on_command(1.5, 999, 0, 0), kResultUnsupported);
}

TEST(Px4Offboard, Words) {
  SetpointKind k;
  Fallback f;
  EXPECT_TRUE(parse_setpoint_kind("body_rates", &k));
  EXPECT_EQ(k, SetpointKind::kBodyRates);
  EXPECT_FALSE(parse_setpoint_kind("position", &k));
  EXPECT_TRUE(parse_fallback("stop_heartbeat", &f));
  EXPECT_EQ(f, Fallback::kStopHeartbeat);
  EXPECT_FALSE(parse_fallback("rtl", &f));
  EXPECT_EQ(nav_state_name(14), "OFFBOARD");
  EXPECT_EQ(nav_state_name(99), "nav_state 99");
}
