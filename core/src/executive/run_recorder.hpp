// run_recorder.hpp - what a run leaves in its output folder, written off the
// control loop: the writer thread drains the loop's ring (timing rows into
// timing.csv, events into the log, in the order the loop pushed them) and
// saves the periodic map snapshots the loop hands over (maps/map_NNNN.grid);
// the recorder also writes maps/world.grid at the start and
// maps/map_final.grid at the end; timing.csv is flushed after each drain
// and its descriptor handed to the crash reporter. With run observers
// (mppi/run_observer.hpp) the loop also copies each iteration into a slot of a
// second preallocated ring (observe()) that the writer thread hands to them,
// together with the map snapshots. The loop's side (row(), snapshot(),
// observe()) does no allocation, formatting, locking or I/O. Internal to mppi_core.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/plugin.hpp"
#include "mppi/run_observer.hpp"
#include "mppi/voxel_grid.hpp"
#include "../loop_records.hpp"

namespace mppi {

class RunRecorder {
 public:
  /// `out` "" records nothing to files (events are still logged). `failsafe`
  /// names the failsafe mode in its log lines.
  RunRecorder(std::string out, const RunSettings& run, std::string failsafe, Logger& log);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  TimingRing& ring() { return *ring_; }

  /// Before start(): calls every observer's on_start() (one that throws is
  /// logged and left out) and allocates the observation slots for `info`'s sizes.
  void start_observers(const std::vector<std::shared_ptr<RunObserver>>& observers, const RunInfo& info);
  bool observing() const { return !observers_.empty(); }
  /// Loop side: the iteration for the observers, copied into a free slot.
  /// When the writer is behind: with a simulated clock the loop waits for a
  /// slot (at most 1 s), with a wall clock it never waits; an iteration that
  /// finds no slot is dropped and counted.
  void observe(const TimingRow& row, double now, const IterationReport& rep, bool optimized, const float* x,
               const float* u, const Reference& ref, double lambda);
  std::uint64_t observations_dropped() const { return obs_dropped_; }

  /// Before the loop: maps/world.grid, the snapshot buffer for `snapshots`
  /// (the map role's grid; null: no snapshots), timing.csv's header, the
  /// writer thread. `final_map` (the controller's map) is saved by finish().
  void start(const VoxelGrid* world, const VoxelGrid* snapshots, const VoxelGrid* final_map);
  /// Loop side: a timing row.
  void row(const TimingRow& r) {
    LoopRecord rec;
    rec.kind = LoopRecord::kRow;
    rec.row = r;
    ring_->push(rec);
  }
  /// Loop side: a snapshot of the controller's map is due at `elapsed` (one
  /// every run.map_snapshot_period; skipped, and counted, while the previous
  /// one is still being written).
  void snapshot(double elapsed);
  /// After the loop: drains the rings, joins the writer, writes
  /// maps/map_final.grid, then the observers' on_finish(stop_reason).
  void finish(const std::string& stop_reason = "");

  std::uint64_t dropped() const { return ring_->dropped(); }
  std::uint64_t snapshots_skipped() const { return snapshots_skipped_; }

 private:
  void writer_main();
  void save_pending_snapshot();
  void save_map(const VoxelGrid& g, const std::string& name);
  void close_timing();
  void drain_observations();
  std::string out_;
  RunSettings run_;
  std::string failsafe_;
  Logger& log_;
  std::unique_ptr<TimingRing> ring_;
  std::FILE* timing_ = nullptr;  // flushed after each drain; its descriptor is fsync'ed on a crash (crash_report.hpp)
  std::thread writer_;
  std::atomic<bool> done_{false};
  // Periodic map snapshots: the control thread copies the grid into snap_
  // (same geometry, allocated before the loop: no allocation) and raises
  // pending_; the writer saves it and lowers the flag.
  const VoxelGrid* map_ = nullptr;
  const VoxelGrid* final_ = nullptr;
  VoxelGrid snap_;
  std::atomic<bool> pending_{false};
  int snap_name_index_ = 0, snapshot_index_ = 0;
  double snap_elapsed_ = 0.0;
  double last_snapshot_ = -1e9;
  std::uint64_t snapshots_skipped_ = 0;
  bool save_maps_ = false;
  // Observers and their single-producer single-consumer ring of slots, sized
  // by start_observers().
  struct Slot {
    RunObservation obs;
    std::vector<float> x, u, nominal, rollouts;
  };
  std::vector<std::shared_ptr<RunObserver>> observers_;
  std::vector<Slot> slots_;
  std::atomic<std::uint64_t> obs_head_{0}, obs_tail_{0};
  std::uint64_t obs_dropped_ = 0;
  bool lockstep_ = false;  // simulated clock: a full ring waits for the writer (at most 1 s)
  int nx_ = 0, nu_ = 0, steps_ = 0, max_rollouts_ = 0;
};

}  // namespace mppi
