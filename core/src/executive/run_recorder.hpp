// run_recorder.hpp - what a run leaves in its output folder, written off the
// control loop: the writer thread drains the loop's ring (timing rows into
// timing.csv, events into the log, in the order the loop pushed them) and
// saves the periodic map snapshots the loop hands over (maps/map_NNNN.grid);
// the recorder also writes maps/world.grid at the start and
// maps/map_final.grid at the end; timing.csv is flushed after each drain
// and its descriptor handed to the crash reporter. The loop's side (row(), snapshot()) does no
// allocation, formatting, locking or I/O. Internal to mppi_core.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include "mppi/config.hpp"
#include "mppi/plugin.hpp"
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
  /// After the loop: drains the ring, joins the writer, writes maps/map_final.grid.
  void finish();

  std::uint64_t dropped() const { return ring_->dropped(); }
  std::uint64_t snapshots_skipped() const { return snapshots_skipped_; }

 private:
  void writer_main();
  void save_pending_snapshot();
  void save_map(const VoxelGrid& g, const std::string& name);
  void close_timing();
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
  double last_snapshot_ = -1e9;
  std::uint64_t snapshots_skipped_ = 0;
};

}  // namespace mppi
