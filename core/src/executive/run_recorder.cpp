#include "run_recorder.hpp"

#include <chrono>
#include <string>
#include <filesystem>

#include <fmt/format.h>

#include "mppi/crash_report.hpp"

namespace fs = std::filesystem;

namespace mppi {

RunRecorder::RunRecorder(std::string out, const RunSettings& run, std::string failsafe, Logger& log)
    : out_(std::move(out)), run_(run), failsafe_(std::move(failsafe)), log_(log),
      ring_(std::make_unique<TimingRing>(1 << 14)) {}

RunRecorder::~RunRecorder() {
  if (writer_.joinable()) {
    done_.store(true);
    writer_.join();
  }
  close_timing();
}

void RunRecorder::close_timing() {
  if (!timing_) return;
  crash::remove_fd(fileno(timing_));
  std::fclose(timing_);
  timing_ = nullptr;
}

void RunRecorder::start(const VoxelGrid* world, const VoxelGrid* map, const VoxelGrid* final_map) {
  const bool maps = !out_.empty() && run_.save_maps;
  final_ = maps ? final_map : nullptr;
  if (maps && (world || map || final_map)) {
    std::error_code ec;
    fs::create_directories(fs::path(out_) / "maps", ec);
  }
  if (maps && world) save_map(*world, "world.grid");
  map_ = maps ? map : nullptr;
  if (map_) {
    snap_.copy_from(*map_);
    snap_.clear_changes();
  }
  if (!out_.empty()) {
    timing_ = std::fopen((fs::path(out_) / "timing.csv").c_str(), "w");
    if (timing_) {
      std::fputs("iteration,time,sample_ms,rollout_ms,cost_ms,update_ms,smooth_ms,total_ms,cycle_ms,"
                 "ess,min_cost,mean_cost,rejected,failsafe,goal,lambda\n", timing_);
      std::fflush(timing_);
      crash::add_fd(fileno(timing_));
    } else {
      log_.warn(fmt::format("cannot write '{}'", (fs::path(out_) / "timing.csv").string()));
    }
  }
  done_.store(false);
  writer_ = std::thread([this] { writer_main(); });
}

void RunRecorder::snapshot(double elapsed) {
  if (!map_ || elapsed - last_snapshot_ < run_.map_snapshot_period) return;
  last_snapshot_ = elapsed;
  if (pending_.load(std::memory_order_acquire)) {
    ++snapshots_skipped_;
    return;
  }
  snap_.copy_from(*map_);  // same geometry: in place, no allocation
  snap_.clear_changes();
  snap_name_index_ = snapshot_index_++;
  pending_.store(true, std::memory_order_release);
}

void RunRecorder::finish() {
  if (writer_.joinable()) {
    done_.store(true);
    writer_.join();
  }
  close_timing();
  if (final_) save_map(*final_, "map_final.grid");
}

void RunRecorder::writer_main() {
  const bool rows = timing_ != nullptr;
  EventAssembler events;
  auto log_event = [this](const EventRecord& e, const std::string& text) {
    switch (e.code) {
      case EventCode::kFailsafeEngaged:
        log_.warn(fmt::format("t={:.2f}s: no fresh state for {:.2f}s: failsafe '{}' engaged", e.v[0], e.v[1],
                              failsafe_));
        break;
      case EventCode::kFailsafeReleased:
        log_.info(fmt::format("t={:.2f}s: state back: failsafe released", e.v[0]));
        break;
      case EventCode::kCycleFailed:
        log_.error(fmt::format("t={:.2f}s: cycle failed ({}): failsafe for this cycle", e.v[0], text));
        break;
      case EventCode::kGoalRefused:
        log_.warn(fmt::format("goal ({:.2f}, {:.2f}, {:.2f}) is outside the map: refused", e.v[0], e.v[1], e.v[2]));
        break;
      case EventCode::kGoalAccepted:
        log_.info(fmt::format("new goal ({:.2f}, {:.2f}, {:.2f}) from the transport", e.v[0], e.v[1], e.v[2]));
        break;
      case EventCode::kProgress:
        log_.info(fmt::format("t={:.1f}s goal {} iteration {:.2f} ms (mean {:.2f})", e.v[0],
                              static_cast<int>(e.v[1]), e.v[2], e.v[3]));
        break;
    }
  };
  auto write_row = [this, rows](const TimingRow& t) {
    if (!rows) return;
    fmt::print(timing_, "{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.6g},{:.6g},{},{},{},{:.6g}\n",
               t.iteration, t.time, t.sample, t.rollout, t.cost, t.update, t.smooth, t.total, t.cycle,
               t.ess, t.min_cost, t.mean_cost, t.rejected, t.failsafe, t.goal, t.lambda);
  };
  auto emit = [&](const LoopRecord& r) { events.feed(r, log_event, write_row); };
  while (!done_.load()) {
    if (ring_->drain(emit) > 0 && rows) std::fflush(timing_);
    save_pending_snapshot();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ring_->drain(emit);
  save_pending_snapshot();
  events.flush(log_event);
  if (rows) std::fflush(timing_);
}

void RunRecorder::save_pending_snapshot() {
  if (!pending_.load(std::memory_order_acquire)) return;
  save_map(snap_, fmt::format("map_{:04d}.grid", snap_name_index_));
  pending_.store(false, std::memory_order_release);
}

void RunRecorder::save_map(const VoxelGrid& g, const std::string& name) {
  std::string why;
  if (!g.save((fs::path(out_) / "maps" / name).string(), &why)) log_.warn("map snapshot: " + why);
}

}  // namespace mppi
