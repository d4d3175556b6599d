#include "run_recorder.hpp"

#include <algorithm>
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
  save_maps_ = maps;
  map_ = maps || observing() ? map : nullptr;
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
  snap_elapsed_ = elapsed;
  pending_.store(true, std::memory_order_release);
}

void RunRecorder::start_observers(const std::vector<std::shared_ptr<RunObserver>>& observers,
                                  const RunInfo& info) {
  for (const auto& o : observers) {
    if (!o) continue;
    try {
      o->on_start(info);
      observers_.push_back(o);
    } catch (const std::exception& e) {
      log_.error(fmt::format("run observer left out: {}", e.what()));
    }
  }
  if (observers_.empty()) return;
  nx_ = info.nx;
  nu_ = info.nu;
  steps_ = info.horizon + 1;
  max_rollouts_ = std::max(0, info.rollouts);
  // As many slots as 64 MB hold (16 to 2048): at 50 Hz, seconds of iterations.
  const std::size_t slot_bytes =
      sizeof(float) * (nx_ + nu_ + static_cast<std::size_t>(steps_) * nx_ * (1 + max_rollouts_)) + sizeof(Slot);
  slots_.resize(std::clamp<std::size_t>((std::size_t{64} << 20) / slot_bytes, 16, 2048));
  lockstep_ = info.clock == ClockMode::kSimulated;
  for (Slot& s : slots_) {
    s.x.resize(nx_);
    s.u.resize(nu_);
    s.nominal.resize(static_cast<std::size_t>(steps_) * nx_);
    s.rollouts.resize(static_cast<std::size_t>(max_rollouts_) * steps_ * nx_);
  }
}

void RunRecorder::observe(const TimingRow& row, double now, const IterationReport& rep, bool optimized,
                          const float* x, const float* u, const Reference& ref, double lambda) {
  if (observers_.empty()) return;
  const auto h = obs_head_.load(std::memory_order_relaxed);
  if (h - obs_tail_.load(std::memory_order_acquire) >= slots_.size()) {
    // Simulated time waits for the writer (at most 1 s: a stuck observer
    // cannot stop the run); wall-clock time never waits.
    if (lockstep_) {
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(1);
      while (h - obs_tail_.load(std::memory_order_acquire) >= slots_.size() && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    if (h - obs_tail_.load(std::memory_order_acquire) >= slots_.size()) {
      ++obs_dropped_;
      return;
    }
  }
  Slot& s = slots_[h % slots_.size()];
  RunObservation& o = s.obs;
  o = RunObservation{};
  o.iteration = row.iteration;
  o.time = now;
  o.elapsed = row.time;
  o.optimized = optimized;
  o.failsafe = row.failsafe;
  if (x) {
    std::copy(x, x + nx_, s.x.begin());
    o.x = s.x.data();
  }
  if (optimized && u) {
    std::copy(u, u + nu_, s.u.begin());
    o.u = s.u.data();
  }
  const std::size_t traj = static_cast<std::size_t>(steps_) * nx_;
  if (optimized && rep.nominal_states && rep.horizon + 1 == steps_ && rep.nx == nx_) {
    std::copy(rep.nominal_states, rep.nominal_states + traj, s.nominal.begin());
    o.nominal = s.nominal.data();
  }
  if (optimized && rep.rollout_states && rep.rollout_count > 0 && rep.horizon + 1 == steps_ && rep.nx == nx_) {
    const int n = std::min(rep.rollout_count, max_rollouts_);
    std::copy(rep.rollout_states, rep.rollout_states + n * traj, s.rollouts.begin());
    o.rollouts = s.rollouts.data();
    o.rollout_count = n;
  }
  o.goal = ref.goal;
  o.goal_index = ref.goal_index;
  o.goal_count = ref.goal_count;
  o.lambda = lambda;
  o.sample_ms = row.sample;
  o.rollout_ms = row.rollout;
  o.cost_ms = row.cost;
  o.update_ms = row.update;
  o.smooth_ms = row.smooth;
  o.iteration_ms = row.total;
  o.cycle_ms = row.cycle;
  o.ess = row.ess;
  o.min_cost = row.min_cost;
  o.mean_cost = row.mean_cost;
  o.rejected = row.rejected;
  obs_head_.store(h + 1, std::memory_order_release);
}

void RunRecorder::drain_observations() {
  auto t = obs_tail_.load(std::memory_order_relaxed);
  const auto h = obs_head_.load(std::memory_order_acquire);
  for (; t < h; ++t) {
    const RunObservation& o = slots_[t % slots_.size()].obs;
    for (const auto& obs : observers_) {
      try {
        obs->on_iteration(o);
      } catch (const std::exception& e) {
        log_.error(fmt::format("run observer: {}", e.what()));
      }
    }
    obs_tail_.store(t + 1, std::memory_order_release);
  }
}

void RunRecorder::finish(const std::string& stop_reason) {
  if (writer_.joinable()) {
    done_.store(true);
    writer_.join();
  }
  close_timing();
  if (final_) save_map(*final_, "map_final.grid");
  for (const auto& o : observers_) {
    try {
      o->on_finish(stop_reason);
    } catch (const std::exception& e) {
      log_.error(fmt::format("run observer: {}", e.what()));
    }
  }
  observers_.clear();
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
    drain_observations();
    save_pending_snapshot();
    std::this_thread::sleep_for(std::chrono::milliseconds(observing() ? 5 : 50));
  }
  ring_->drain(emit);
  drain_observations();
  save_pending_snapshot();
  events.flush(log_event);
  if (rows) std::fflush(timing_);
}

void RunRecorder::save_pending_snapshot() {
  if (!pending_.load(std::memory_order_acquire)) return;
  if (save_maps_) save_map(snap_, fmt::format("map_{:04d}.grid", snap_name_index_));
  for (const auto& o : observers_) {
    try {
      o->on_map(snap_, snap_elapsed_);
    } catch (const std::exception& e) {
      log_.error(fmt::format("run observer: {}", e.what()));
    }
  }
  pending_.store(false, std::memory_order_release);
}

void RunRecorder::save_map(const VoxelGrid& g, const std::string& name) {
  std::string why;
  if (!g.save((fs::path(out_) / "maps" / name).string(), &why)) log_.warn("map snapshot: " + why);
}

}  // namespace mppi
