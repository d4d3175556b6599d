// The controller (mppi_run with the px4 transport, lock-step) and mppi_sim
// --px4 (the vehicle on PX4's uXRCE-DDS topics) in two processes over
// loopback DDS fly the paper's 3D partially observable scenario
// (config/forest_3d_poc.yaml: forest, field-of-view map, wind, sensor noise,
// model error) to a first goal 9.4 m out with reduced K (512; T 100), through
// PX4's Offboard sequence: heartbeat, switch to Offboard and arm by vehicle
// commands, then thrust and torque setpoints normalised by the vehicle's
// maxima (also actuator motors and body rates). Lock-step: nothing depends on the machine's speed (the `timeout`
// wrapper is only a safety net). The full mission is run by hand
// (docs/results.md, "PX4 Offboard").
#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "common/summary_json.hpp"
#include "dds/dds_test_util.hpp"

using namespace mppi_test;
namespace fs = std::filesystem;

namespace {
// One flight with the given setpoint kind on `domain`; `faults`: mppi_run --faults for the
// controller (state dropouts: the executive's failsafe, so the transport's hover fallback).
void fly(const std::string& setpoint, const std::string& domain, const std::string& faults = "") {
  const std::string src = MPPI_TEST_SOURCE_DIR, bin = MPPI_TEST_BINARY_DIR;
  const fs::path out = fs::path(bin) / "tests" / ("px4_two_process_" + setpoint + (faults.empty() ? "" : "_faults"));
  fs::remove_all(out);
  const std::string config = " " + src + "/config/forest_3d_poc.yaml";
  const std::string common = " --no-plots --quiet --set 'mission.goals=[[5, 8, 1.5]]' --set reference.params.land=false"
                             " --set mission.timeout=60 --set controller.rollouts=512 --set controller.horizon=100";
  const std::string guard = "timeout -k 10 240 ";
  Child sim(guard + bin + "/bin/mppi_sim" + config + " --px4 --domain " + domain + " --output " +
            (out / "sim").string() + " --lockstep-timeout 60" + common);
  Child ctl(guard + bin + "/bin/mppi_run" + config + " --output " + (out / "ctl").string() + common +
            (faults.empty() ? "" : " --faults " + faults) +
            " --set 'transport={plugin: px4, params: {domain_id: " + domain +
            ", lockstep: true, arm: true, set_offboard: true, setpoint: " + setpoint + ", fallback: hover}}'");
  ASSERT_TRUE(sim.started() && ctl.started());
  const int sim_rc = sim.wait();
  const int ctl_rc = ctl.wait();
  EXPECT_EQ(sim_rc, 0) << "mppi_sim:\n" << sim.output();
  EXPECT_EQ(ctl_rc, 0) << "mppi_run:\n" << ctl.output();
  const auto s = read_json(out / "sim" / "summary.json");
  const auto c = read_json(out / "ctl" / "summary.json");
  ASSERT_FALSE(s.is_null()) << sim.output();
  ASSERT_FALSE(c.is_null()) << ctl.output();

  // The mission, flown through PX4's conventions.
  EXPECT_EQ(s.value("stop_reason", std::string()), "mission complete") << s.dump(1);
  EXPECT_EQ(num(s, "goals_reached"), 1.0);
  EXPECT_EQ(num(s, "n_collisions"), 0.0);
  EXPECT_GT(num(s, "distance_m"), 0.9 * std::hypot(5.0, 8.0, 0.5));

  // PX4's side: the Offboard sequence happened (two vehicle commands: mode, arm), the
  // heartbeat never paused longer than 1/10 Hz (simulated time), Offboard was never lost, every
  // offboard step had its setpoint, and none came before Offboard.
  const double steps = num(s, "sim_steps");
  EXPECT_EQ(num(s, "px4_sim_armed"), 1.0);
  EXPECT_EQ(num(s, "px4_sim_vehicle_commands"), 2.0);
  EXPECT_NEAR(num(s, "px4_sim_max_heartbeat_gap"), 0.1, 1e-6);
  EXPECT_EQ(num(s, "px4_sim_offboard_losses"), 0.0);
  EXPECT_EQ(num(s, "px4_sim_setpoints_refused"), 0.0);
  const double offboard = num(s, "px4_sim_offboard_steps");
  EXPECT_GT(offboard, steps - 80) << "Offboard within about 1.5 s (offboard_delay 1 s)";
  // The step on which PX4 switched had no setpoint yet (the controller learns it from the next
  // status); with faults, a step where the fallback begins or ends may lack one too.
  // The setpoint topics are best effort (as PX4's are): on a loaded machine a step's setpoint can
  // arrive after the step, which then holds the previous one; allow a few.
  const double late = 3.0;
  if (faults.empty()) {
    EXPECT_LE(num(s, "px4_sim_setpoints_applied"), offboard - 1);
    EXPECT_GE(num(s, "px4_sim_setpoints_applied"), offboard - 1 - late);
  } else {
    EXPECT_GE(num(s, "px4_sim_setpoints_applied"), offboard - 1 - 2 * num(c, "px4_fallbacks") - late);
  }
  EXPECT_EQ(num(s, "sim_commands_rejected"), 0.0);
  EXPECT_EQ(num(s, "sim_lockstep_timeouts"), 0.0);
  // Heartbeats at 10 Hz of simulated time over the run (from the first one on).
  const double heartbeats = num(s, "px4_sim_heartbeats");
  EXPECT_NEAR(heartbeats, num(s, "time_s") * 10.0, 3.0);

  // The controller's side: every odometry sample accepted, no fallback, PX4's mode change logged.
  EXPECT_EQ(num(c, "px4_odom_accepted"), steps) << c.dump(1);
  EXPECT_EQ(num(c, "px4_odom_dropped_nan") + num(c, "px4_odom_dropped_frame") + num(c, "px4_odom_dropped_stale") +
                num(c, "px4_odom_dropped_quaternion") + num(c, "px4_odom_dropped_out_of_order"),
            0.0);
  if (faults.empty()) {
    EXPECT_EQ(num(c, "px4_fallbacks"), 0.0);
    EXPECT_EQ(num(c, "px4_fallback_setpoints"), 0.0);
  } else {
    // Each state dropout long enough for the executive's failsafe: one hover fallback, a hover
    // setpoint on every failsafe cycle, then the optimizer's again.
    EXPECT_GE(num(c, "px4_fallbacks"), 1.0) << c.dump(1);
    EXPECT_EQ(num(c, "px4_fallbacks"), num(c, "failsafe_engagements"));
    EXPECT_EQ(num(c, "px4_optimizer_failures"), num(c, "px4_fallbacks"));
    EXPECT_EQ(num(c, "px4_fallback_setpoints"), num(c, "failsafe_cycles"));
    EXPECT_NE(ctl.output().find("fallback hover ends"), std::string::npos);
  }
  EXPECT_EQ(num(c, "px4_vehicle_commands_refused"), 0.0);
  // Sent and received heartbeats: the one of the last step may leave after the simulator's end.
  EXPECT_GE(num(c, "px4_heartbeats"), heartbeats);
  EXPECT_LE(num(c, "px4_heartbeats"), heartbeats + 1);
  EXPECT_EQ(num(c, "px4_setpoints") + num(c, "px4_fallback_setpoints"), num(s, "px4_sim_setpoints_applied"));
  EXPECT_GE(num(c, "px4_mode_changes"), 2.0);
  EXPECT_NE(ctl.output().find("-> armed, OFFBOARD"), std::string::npos) << ctl.output();
  std::printf("px4 two-process (%s): %s, %.0f steps (%.0f in Offboard), %.2f m, %g collisions, controller wall %.2f s\n",
              setpoint.c_str(), s.value("stop_reason", std::string("?")).c_str(), steps, offboard, num(s, "distance_m"),
              num(s, "n_collisions"), num(c, "wall_time_s"));
}

}  // namespace

TEST(Px4TwoProcess, ThrustTorqueSetpoints) { fly("thrust_torque", "87"); }
TEST(Px4TwoProcess, ActuatorMotorsSetpoints) { fly("actuator_motors", "150"); }
// Body rates: the simulated vehicle's rate loop is a proportional term (docs/px4.md).
TEST(Px4TwoProcess, BodyRatesSetpoints) { fly("body_rates", "151"); }
// Two 0.8 s state dropouts (seed 3: at about 3.4 s and 6.9 s): hover fallback, then back to MPPI.
TEST(Px4TwoProcess, HoverFallbackOnStateDropouts) {
  fly("thrust_torque", "152", "period=3,seed=3,length=0.8,kinds=dropout");
}
