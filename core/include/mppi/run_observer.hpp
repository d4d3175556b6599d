// mppi/run_observer.hpp - a run's iterations handed to code outside the core
// (the MCAP recorder, the live Foxglove server: libs/run_record), off the
// control loop.
//
// The loop copies each iteration (state, command, optimal trajectory, rollout
// subsample, timing and MPPI internals) into a preallocated slot of a ring (no
// allocation, locking or I/O; when the ring is full a simulated-clock run
// waits for a slot, at most 1 s, and a wall-clock run never waits; an
// iteration without a slot is dropped and counted: summary.json
// "observer_records_dropped"); the executive's writer thread
// hands the slots to every observer in order. Observers run on that thread
// only: they may allocate, format, compress and write, and must not block for
// long (a slow observer makes the ring drop, never slows the loop).
#pragma once

#include <cstdint>
#include <string>

#include "mppi/transport.hpp"
#include "mppi/types.hpp"

namespace mppi {

class Dynamics;
class VoxelGrid;
struct PipelineConfig;

/// What an observer learns before the first iteration (valid until on_finish()).
struct RunInfo {
  const PipelineConfig* config = nullptr;
  const Dynamics* dynamics = nullptr;  ///< const conversions (odometry_from_state(), ...) only
  ClockMode clock = ClockMode::kSimulated;
  const VoxelGrid* world = nullptr;    ///< the exact world's grid (constant during the run), or null
  std::string output_dir;              ///< "" = no output folder
  Logger* log = nullptr;
  int nx = 0, nu = 0, horizon = 0;     ///< horizon T: trajectories hold T + 1 states
  int rollouts = 0;                    ///< rollout subsample size (controller.visualize_rollouts)
  double dt = 0.0;                     ///< [s] per horizon step
};

/// One control iteration; pointers are valid during the call only.
struct RunObservation {
  std::uint64_t iteration = 0;
  double time = 0.0;          ///< transport clock [s] (stamp of the messages)
  double elapsed = 0.0;       ///< since the start [s]
  bool optimized = false;     ///< false: the failsafe (or a failed cycle) sent the command; u, nominal unset
  int failsafe = 0;           ///< 1 while the failsafe is engaged
  const float* x = nullptr;   ///< nx: the state the iteration used (null before the first state)
  const float* u = nullptr;   ///< nu: the command sent (optimized only)
  const float* nominal = nullptr;   ///< (horizon + 1) x nx (optimized only)
  const float* rollouts = nullptr;  ///< rollout_count x (horizon + 1) x nx
  int rollout_count = 0;
  Pose goal;                  ///< the reference's current goal
  int goal_index = 0, goal_count = 0;
  double lambda = 0.0;        ///< temperature used
  double sample_ms = 0, rollout_ms = 0, cost_ms = 0, update_ms = 0, smooth_ms = 0;
  double iteration_ms = 0;    ///< optimizer time
  double cycle_ms = 0;        ///< whole control cycle
  double ess = 0, min_cost = 0, mean_cost = 0;
  int rejected = 0;
};

class RunObserver {
 public:
  virtual ~RunObserver() = default;
  /// Before the loop, on the executive's thread. Throwing leaves the observer out of the run (logged).
  virtual void on_start(const RunInfo& info) = 0;
  /// Writer thread, once per iteration, in order.
  virtual void on_iteration(const RunObservation& obs) = 0;
  /// Writer thread: a snapshot of the controller's map taken `elapsed` seconds
  /// after the start (one every run.map_snapshot_period).
  virtual void on_map(const VoxelGrid& map, double elapsed) { (void)map; (void)elapsed; }
  /// After the loop (every iteration delivered), on the executive's thread:
  /// finish files, stop servers. `status` is summary.json's stop reason.
  virtual void on_finish(const std::string& stop_reason) = 0;
};

}  // namespace mppi
