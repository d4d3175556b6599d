// mppi/dds/simulator_loop.hpp - a simulator transport plugin (the pipeline's
// `simulator`) run as the simulator side of the lock-step protocol: what
// mppi_sim does once it has built its pipeline.
//
// Each step: the estimate and the true state (Transport::latest_state(),
// true_state()) become odometry through the dynamics' odometry_from_state()
// and go out with the clock (SimulatorLockstep::publish_step); the reference
// provider, if any, is updated with the estimate (the simulator scores the
// mission against the reference the controller tracks); the command is
// awaited (lock-step) or the newest one taken (free run), turned back into the
// model's control vector (invert_command) and applied (send_command); then
// report(), finished() and advance_to(t + 1/rate). Free run paces the steps on
// the wall clock.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mppi/dds/lockstep.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/reference.hpp"
#include "mppi/transport.hpp"

namespace mppi {
namespace dds {

struct SimulatorLoopOptions {
  double rate = 50.0;       ///< steps per second
  double duration = 0.0;    ///< stop after this many simulated seconds; <= 0: when the simulator finishes
  bool free_run = false;    ///< wall-clock pacing, the newest command (no lock-step)
  bool quiet = false;       ///< no start-up line
  std::string name = "mppi_sim";  ///< prefix of the log lines
  /// Called each step before its odometry goes out, with the step's time and
  /// the estimate's odometry (null when there is none), which it may change
  /// (another frame): what else the environment publishes with the step (TF:
  /// mppi_sim's Nav2 side). May be empty.
  std::function<void(double t, OdometryData* estimate)> on_step;
};

struct SimulatorLoopResult {
  bool ok = true;
  std::string stop_reason;  ///< the simulator's reason, "duration", "signal" or "error: ..."
  std::uint64_t steps = 0, applied = 0, rejected = 0, timeouts = 0, repeats = 0;
  double worst_residual = 0.0;  ///< of the applied commands' inversions
  /// sim_steps, sim_commands_applied, sim_commands_rejected,
  /// sim_command_inversion_residual_max, sim_lockstep_timeouts, sim_lockstep_repeats.
  std::vector<Metric> metrics() const;
};

/// With a twist link (SimulatorLockstep::Options::twist) the command's
/// numbers go to the controls by name (TwistLayout) instead of inverting.
/// Runs `sim` (a transport of ClockMode::kSimulated, initialised) against the
/// controller on `link` (attached, node announced) until the simulator
/// finishes, the duration elapses, `stop` is raised, the lock-step times out
/// or a plugin throws; then publishes the end of run (SimulatorLockstep::finish).
/// Calls sim.start() first; does not call sim.stop().
SimulatorLoopResult run_simulator_loop(Transport& sim, const Dynamics& dyn, ReferenceProvider* reference,
                                       SimulatorLockstep& link, const SimulatorLoopOptions& options, Logger& log,
                                       const std::atomic<bool>& stop);

/// The wire carries rotor speeds (`wrench` false) or force xyz + torque xyz;
/// the simulator takes the dynamics' control vector. Inverts the dynamics' own
/// forward conversion (command_to_actuators / command_to_wrench) by damped
/// Gauss-Newton from *u (the previous command): no vehicle knowledge. Returns
/// the relative residual |f(u) - target| / max(1, |target|) (inf when the
/// conversion fails); *u is the best point found.
double invert_command(const Dynamics& dyn, bool wrench, const std::vector<double>& target, std::vector<float>* u);

}  // namespace dds
}  // namespace mppi
