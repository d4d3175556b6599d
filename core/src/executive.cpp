#include "mppi/executive.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/map_source.hpp"
#include "mppi/mission.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/voxel_grid.hpp"
#include "fault_injection.hpp"
#include "loop_records.hpp"
#include "map_watch.hpp"

namespace fs = std::filesystem;

namespace mppi {

// ---------------------------------------------------------------- logging
void StderrLogger::log(Level level, const std::string& message) {
  if (level < min_) return;
  static std::mutex mu;
  const char* tag = level == Level::kDebug ? "debug" : level == Level::kInfo ? "info"
                  : level == Level::kWarn  ? "warn"  : "error";
  std::lock_guard<std::mutex> lock(mu);
  std::fprintf(stderr, "[mppi %s] %s\n", tag, message.c_str());
}

Logger::Level StderrLogger::parse(const std::string& n) {
  if (n == "debug") return Level::kDebug;
  if (n == "warn") return Level::kWarn;
  if (n == "error") return Level::kError;
  return Level::kInfo;
}

// ---------------------------------------------------------------- signals
namespace {
std::atomic<Executive*> g_active{nullptr};
extern "C" void mppi_on_signal(int) {
  if (Executive* e = g_active.load()) e->request_stop();
}

bool finite_state(const float* x, int n) {
  for (int i = 0; i < n; ++i) {
    std::uint32_t bits;
    std::memcpy(&bits, &x[i], 4);
    if ((bits & 0x7f800000u) == 0x7f800000u) return false;  // inf or NaN, immune to -ffast-math
  }
  return true;
}
/// Resident set size in MiB from a pre-opened /proc/self/statm (no allocation).
double rss_mib(int fd) {
  if (fd < 0) return 0.0;
  char buf[128];
  const ssize_t n = pread(fd, buf, sizeof(buf) - 1, 0);
  if (n <= 0) return 0.0;
  buf[n] = 0;
  unsigned long size = 0, resident = 0;
  if (std::sscanf(buf, "%lu %lu", &size, &resident) != 2) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}
}  // namespace

struct Executive::Impl {
  PipelineConfig config;
  ExecutiveOptions options;
  std::unique_ptr<StderrLogger> own_logger;
  Logger* log = nullptr;
  std::unique_ptr<Registry> registry;
  std::unique_ptr<LoadedPipeline> p;
  std::shared_ptr<Transport> transport;     // p->transport, or the fault injector around it
  FaultInjector* faults = nullptr;
  std::atomic<bool> stop{false};
  std::string out;  // output folder ("" = none)
  double duration = 0.0;

  // loop state (preallocated)
  std::vector<float> x, u_fail, u_last;
  OdometryData odom;  // preallocated (short frame names stay in the small-string buffer)
  std::unique_ptr<MissionTracker> tracker;
  std::unique_ptr<TimingRing> ring;
  std::thread writer;
  std::atomic<bool> writer_done{false};
  std::ofstream timing;
  // statistics (Welford)
  std::uint64_t n_iter = 0;
  double mean_ms = 0, m2_ms = 0, max_ms = 0;
  std::uint64_t rejected_states = 0, failsafe_cycles = 0, failsafe_engaged = 0, rejected_goals = 0;
  std::uint64_t all_rejected_iters = 0;
  std::uint64_t out_of_order = 0, duplicates = 0, plugin_errors = 0, clock_backwards = 0;
  int statm_fd = -1;
  int snapshot_index = 0;
  // Periodic map snapshots: the control thread copies the grid into snap_grid
  // (same geometry, allocated before the loop: no allocation) and raises
  // snap_pending; the writer thread saves it as maps/map_<snap_name_index>.grid
  // and lowers the flag. A snapshot due while the previous one is still being
  // written is skipped (counted), never waited for.
  VoxelGrid snap_grid;
  std::atomic<bool> snap_pending{false};
  int snap_name_index = 0;
  std::uint64_t snapshots_skipped = 0;
  void save_pending_snapshot();
  void save_map(const VoxelGrid& g, const std::string& name);  // maps/<name>, a warning on failure

  VoxelGrid* controller_map() const { return p->controller_map(); }
  void start_writer();
  void stop_writer();
  void write_map_snapshot(const std::string& name);
  RunResult loop();
};

Executive::Executive() : impl_(std::make_unique<Impl>()) {}
Executive::~Executive() {
  if (g_active.load() == this) g_active.store(nullptr);
  if (impl_) {
    impl_->stop_writer();
    if (impl_->statm_fd >= 0) close(impl_->statm_fd);
  }
}

void Executive::request_stop() { impl_->stop.store(true); }

std::unique_ptr<Executive> Executive::create(const PipelineConfig& config, const ExecutiveOptions& options,
                                             std::string* error) {
  std::unique_ptr<Executive> e(new Executive());
  Impl& I = *e->impl_;
  I.config = config;
  I.options = options;
  if (options.logger) {
    I.log = options.logger;
  } else {
    I.own_logger = std::make_unique<StderrLogger>(StderrLogger::parse(config.run.log_level));
    I.log = I.own_logger.get();
  }
  if (options.seed >= 0) I.config.controller.seed = options.seed;
  I.out = options.output_dir.empty() ? config.run.output : options.output_dir;
  I.duration = options.duration >= 0 ? options.duration : config.run.duration;
  if (!I.out.empty()) {
    std::error_code ec;
    fs::create_directories(I.out, ec);
    if (ec) {
      if (error) *error = fmt::format("cannot create output folder '{}': {}", I.out, ec.message());
      return nullptr;
    }
  }
  RegistryOptions ro;
  ro.plugin_paths = I.config.plugin_paths;
  I.registry = std::make_unique<Registry>(ro);
  BuildOptions bo;
  bo.with_transport = true;
  bo.with_optimizer = true;
  bo.output_dir = I.out;
  std::string why;
  I.p = build_pipeline(I.config, *I.registry, bo, I.log, &why);
  if (!I.p) {
    if (error) *error = why;
    return nullptr;
  }
  if (!I.p->transport) {
    if (error) *error = "pipeline has no transport";
    return nullptr;
  }
  const int nx = I.p->dynamics->nx(), nu = I.p->dynamics->nu();
  I.transport = I.p->transport;
  if (!options.faults.empty()) {
    FaultSpec spec;
    if (!FaultSpec::parse(options.faults, &spec, &why)) {
      if (error) *error = why;
      return nullptr;
    }
    auto fi = std::make_shared<FaultInjector>(I.p->transport, spec, nx);
    I.faults = fi.get();
    I.transport = fi;
    I.log->info(fmt::format("fault injection on: {}", options.faults));
  }
  I.statm_fd = open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  I.x.assign(nx, 0.f);
  I.u_fail.assign(nu, 0.f);
  I.u_last.assign(nu, 0.f);
  I.p->dynamics->nominal_control(I.u_last.data());
  if (I.config.has_mission) I.tracker = std::make_unique<MissionTracker>(I.config.mission);
  I.ring = std::make_unique<TimingRing>(1 << 14);
  return e;
}

void Executive::Impl::start_writer() {
  // The writer thread formats the timing rows (timing.csv, when there is an
  // output folder) and logs the loop's events, in the order the loop pushed them.
  if (!out.empty()) {
    timing.open(fs::path(out) / "timing.csv", std::ios::trunc);
    timing << "iteration,time,sample_ms,rollout_ms,cost_ms,update_ms,smooth_ms,total_ms,cycle_ms,"
              "ess,min_cost,mean_cost,rejected,failsafe,goal\n";
    timing.flush();
  }
  writer_done.store(false);
  writer = std::thread([this] {
    const bool rows = timing.is_open();
    EventAssembler events;
    auto log_event = [this](const EventRecord& e, const std::string& text) {
      switch (e.code) {
        case EventCode::kFailsafeEngaged:
          log->warn(fmt::format("t={:.2f}s: no fresh state for {:.2f}s: failsafe '{}' engaged", e.v[0], e.v[1],
                                config.controller.failsafe));
          break;
        case EventCode::kFailsafeReleased:
          log->info(fmt::format("t={:.2f}s: state back: failsafe released", e.v[0]));
          break;
        case EventCode::kCycleFailed:
          log->error(fmt::format("t={:.2f}s: cycle failed ({}): failsafe for this cycle", e.v[0], text));
          break;
        case EventCode::kGoalRefused:
          log->warn(fmt::format("goal ({:.2f}, {:.2f}, {:.2f}) is outside the map: refused", e.v[0], e.v[1], e.v[2]));
          break;
        case EventCode::kGoalAccepted:
          log->info(fmt::format("new goal ({:.2f}, {:.2f}, {:.2f}) from the transport", e.v[0], e.v[1], e.v[2]));
          break;
        case EventCode::kProgress:
          log->info(fmt::format("t={:.1f}s goal {} iteration {:.2f} ms (mean {:.2f})", e.v[0],
                                static_cast<int>(e.v[1]), e.v[2], e.v[3]));
          break;
      }
    };
    auto write_row = [this, rows](const TimingRow& t) {
      if (!rows) return;
      timing << fmt::format("{},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.3f},{:.6g},{:.6g},{},{},{}\n",
                            t.iteration, t.time, t.sample, t.rollout, t.cost, t.update, t.smooth, t.total,
                            t.cycle, t.ess, t.min_cost, t.mean_cost, t.rejected, t.failsafe, t.goal);
    };
    auto emit = [&](const LoopRecord& r) { events.feed(r, log_event, write_row); };
    while (!writer_done.load()) {
      if (ring->drain(emit) > 0 && rows) timing.flush();
      save_pending_snapshot();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ring->drain(emit);
    save_pending_snapshot();
    events.flush(log_event);
    if (rows) timing.flush();
  });
}

void Executive::Impl::stop_writer() {
  if (writer.joinable()) {
    writer_done.store(true);
    writer.join();
  }
  if (timing.is_open()) timing.close();
}

void Executive::Impl::save_pending_snapshot() {
  if (!snap_pending.load(std::memory_order_acquire)) return;
  save_map(snap_grid, fmt::format("map_{:04d}.grid", snap_name_index));
  snap_pending.store(false, std::memory_order_release);
}

void Executive::Impl::save_map(const VoxelGrid& g, const std::string& name) {
  std::string why;
  if (!g.save((fs::path(out) / "maps" / name).string(), &why)) log->warn("map snapshot: " + why);
}

void Executive::Impl::write_map_snapshot(const std::string& name) {
  if (out.empty() || !config.run.save_maps) return;
  const VoxelGrid* g = controller_map();
  if (!g) return;
  std::error_code ec;
  fs::create_directories(fs::path(out) / "maps", ec);
  save_map(*g, name);
}

RunResult Executive::run() {
  using SigHandler = void (*)(int);
  SigHandler old_int = nullptr, old_term = nullptr;
  if (impl_->options.handle_signals) {
    g_active.store(this);
    old_int = std::signal(SIGINT, mppi_on_signal);
    old_term = std::signal(SIGTERM, mppi_on_signal);
  }
  RunResult r = impl_->loop();
  if (impl_->options.handle_signals) {
    std::signal(SIGINT, old_int == SIG_ERR ? SIG_DFL : old_int);
    std::signal(SIGTERM, old_term == SIG_ERR ? SIG_DFL : old_term);
    g_active.store(nullptr);
  }
  return r;
}

RunResult Executive::Impl::loop() {
  using clock = std::chrono::steady_clock;
  RunResult result;
  Transport& tr = *transport;
  Dynamics& dyn = *p->dynamics;
  Optimizer& opt = *p->optimizer;
  const int nx = dyn.nx(), nu = dyn.nu();
  const ControllerSettings& cs = config.controller;
  const double period = 1.0 / cs.rate;
  const bool lockstep = tr.clock_mode() == ClockMode::kSimulated;
  const int max_consecutive_errors = std::max(1, static_cast<int>(cs.rate * 0.5));  // 0.5 s of failures
  std::string stop_reason;
  std::string error;

  // Map snapshots: the buffer and the folder are made here, before the loop.
  const VoxelGrid* snap_src = (config.run.save_maps && !out.empty() && p->map) ? controller_map() : nullptr;
  const bool snapshots = snap_src != nullptr;
  if (snapshots) {
    snap_grid.copy_from(*snap_src);
    snap_grid.clear_changes();
    std::error_code ec;
    fs::create_directories(fs::path(out) / "maps", ec);
  }
  start_writer();
  if (!out.empty()) {
    if (p->world_grid && config.run.save_maps) {
      std::error_code ec;
      fs::create_directories(fs::path(out) / "maps", ec);
      std::string why;
      p->world_grid->save((fs::path(out) / "maps" / "world.grid").string(), &why);
    }
    if (const WorldGeometry* g = p->geometry) {
      std::ofstream f(fs::path(out) / "world_primitives.txt");
      for (const auto& line : g->primitives()) f << line << "\n";
    }
  }

  MapWatch map_watch(controller_map());
  Reference ref;
  if (tracker) ref = tracker->reference();
  opt.reset();
  double last_snapshot = -1e9;
  double t_start = 0.0;
  bool failsafe = false;
  bool external_goal = false;
  double prev_now = -1e300;
  int consecutive_errors = 0;
  const double rss_start = rss_mib(statm_fd);
  double rss_max = rss_start, rss_after_warmup = 0.0;
  double last_state_time = -1e9;
  bool have_u_last = false;  // u_last holds a command sent by the optimizer (for Dynamics::observe)
  auto wall_start = clock::now();
  auto next_tick = wall_start;
  try {
    tr.start();
    t_start = tr.now();
    last_state_time = t_start;
    while (!stop.load()) {
      const auto cycle_begin = clock::now();
      const double now = tr.now();
      if (now < prev_now) ++clock_backwards;
      prev_now = now;
      const double elapsed = now - t_start;
      if (duration > 0 && elapsed >= duration) { stop_reason = "duration"; break; }
      std::string why;
      if (tr.finished(&why)) { stop_reason = why.empty() ? "transport finished" : why; break; }

      // ---- state in
      StateSample s = tr.latest_state();
      bool have_state = false;
      if (s.x != nullptr) {
        if (s.fresh && s.time < last_state_time) {
          ++out_of_order;  // older than what we already used: drop
        } else if (s.fresh && s.time == last_state_time && last_state_time > t_start) {
          ++duplicates;
        } else if (s.fresh) {
          if (finite_state(s.x, nx)) {
            std::copy(s.x, s.x + nx, x.begin());
            dyn.normalize_state(x.data());
            last_state_time = s.time;
          } else {
            ++rejected_states;
          }
        }
        have_state = (now - last_state_time) <= cs.state_timeout;
      }
      const bool want_failsafe = !have_state;
      if (want_failsafe && !failsafe) {
        ++failsafe_engaged;
        push_event(*ring, EventCode::kFailsafeEngaged, elapsed, now - last_state_time);
      } else if (!want_failsafe && failsafe) {
        push_event(*ring, EventCode::kFailsafeReleased, elapsed);
        opt.reset();
        dyn.reset_observer();
      }
      if (want_failsafe) have_u_last = false;
      failsafe = want_failsafe;

      StageTimes st;
      double iter_ms = 0.0;
      const float* nominal_states = nullptr;
      const float* rollout_states = nullptr;
      int rollout_count = 0;
      const OptimizerDiagnostics* diag = nullptr;
      bool cycle_failed = false;
      if (!failsafe) {
       try {
        if (faults && faults->take_throw()) throw PluginError("injected fault: a plugin threw in the middle of the run");
        // ---- mission and goals
        double pos[3];
        dyn.position(x.data(), pos);
        std::array<double, 3> g;
        if (tr.poll_goal(&g)) {
          const VoxelGrid* m = controller_map();
          if (m && !m->contains_point(g[0], g[1], g[2])) {
            ++rejected_goals;
            push_event(*ring, EventCode::kGoalRefused, g[0], g[1], g[2]);
          } else {
            external_goal = true;  // a goal from outside replaces the mission's goals
            ref.position = g;
            ref.next_position = g;
            ref.landing = false;
            push_event(*ring, EventCode::kGoalAccepted, g[0], g[1], g[2]);
          }
        }
        // speed for the "landed and slow" test: |v| is frame-independent, so the body-frame twist will do
        const double* vel = nullptr;
        if (dyn.odometry_from_state(x.data(), &odom, nullptr)) vel = odom.linear_velocity.data();
        if (tracker && !external_goal) ref = tracker->update(pos, vel);
        opt.set_reference(ref);
        // ---- map update
        if (p->map && p->map_grid && !(faults && faults->map_stalled())) {
          MapUpdateInput in;
          in.time = elapsed;
          in.state = x.data();
          in.position = {pos[0], pos[1], pos[2]};
          in.yaw = nx >= 6 ? x[5] : 0.0;
          in.reference = &ref;
          p->map->update(in, *p->map_grid);
        }
        // ---- the optimizer hears of every change of the controller's map, whoever
        // made it (the map source above, a transport's map cloud in latest_state(), ...)
        map_watch.sync(opt);
        // ---- model observer (e.g. the quadrotor's external-force estimate)
        dyn.observe(x.data(), last_state_time, have_u_last ? u_last.data() : nullptr);
        // ---- optimize
        const auto t0 = clock::now();
        const float* u0 = opt.iterate(x.data());
        const auto t1 = clock::now();
        iter_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
        diag = &opt.diagnostics();
        if (diag->all_rejected) ++all_rejected_iters;
        std::copy(u0, u0 + nu, u_last.begin());
        have_u_last = true;
        CommandOut cmd;
        cmd.time = last_state_time;
        cmd.computation_time = iter_ms * 1e-3;
        cmd.u = u_last.data();
        tr.send_command(cmd);
        // For the transport's report (after the command went out, before the shift):
        // the optimal trajectory from x0 and the recorded rollouts (visualize_rollouts).
        nominal_states = opt.nominal_states();
        rollout_count = 0;
        rollout_states = cs.visualize_rollouts > 0 ? opt.rollout_states(&rollout_count) : nullptr;
        opt.shift();
        st = opt.last_times();
        ++n_iter;
        const double d = iter_ms - mean_ms;
        mean_ms += d / static_cast<double>(n_iter);
        m2_ms += d * (iter_ms - mean_ms);
        max_ms = std::max(max_ms, iter_ms);
        consecutive_errors = 0;
       } catch (const std::exception& e) {
        // A plugin failed inside the cycle: hold the failsafe for this cycle and go on;
        // give up when it keeps failing (a persistent fault is an error, not a glitch).
        ++plugin_errors;
        cycle_failed = true;
        if (++consecutive_errors == 1 || plugin_errors % 100 == 0)
          push_event(*ring, EventCode::kCycleFailed, elapsed, 0, 0, 0, e.what());
        if (consecutive_errors > max_consecutive_errors)
          throw std::runtime_error(fmt::format("{} consecutive cycles failed; last: {}", consecutive_errors, e.what()));
        opt.reset();
        diag = nullptr;
       }
      }
      if (failsafe || cycle_failed) {
        ++failsafe_cycles;
        if (cs.failsafe != "stop") {
          dyn.nominal_control(u_fail.data());
          if (cs.failsafe == "land") u_fail[0] *= 0.95f;  // gentle descent below the nominal (hover) input
          CommandOut cmd;
          cmd.time = now;
          cmd.u = u_fail.data();
          cmd.failsafe = true;
          tr.send_command(cmd);
        }
      }

      // ---- diagnostics
      IterationReport rep;
      rep.iteration = n_iter;
      rep.time = elapsed;
      rep.iteration_ms = iter_ms;
      rep.failsafe_state = failsafe ? 1 : 0;
      rep.reference = &ref;
      if (diag) {
        rep.effective_sample_size = diag->effective_sample_size;
        rep.min_cost = diag->min_cost;
        rep.mean_cost = diag->mean_cost;
        rep.nominal_states = nominal_states;
        rep.rollout_states = rollout_states;
        rep.rollout_count = rollout_states ? rollout_count : 0;
      }
      rep.horizon = opt.horizon();
      rep.nx = nx;
      tr.report(rep);
      LoopRecord rec;
      rec.kind = LoopRecord::kRow;
      rec.row = TimingRow{n_iter, elapsed, st.sample, st.rollout, st.cost, st.update, st.smooth, iter_ms,
                          std::chrono::duration<double, std::milli>(clock::now() - cycle_begin).count(),
                          diag ? diag->effective_sample_size : 0.0, diag ? diag->min_cost : 0.0,
                          diag ? diag->mean_cost : 0.0, diag ? diag->rejected : 0, failsafe ? 1 : 0,
                          ref.goal_index};
      ring->push(rec);

      if (snapshots && elapsed - last_snapshot >= config.run.map_snapshot_period) {
        last_snapshot = elapsed;
        if (!snap_pending.load(std::memory_order_acquire)) {
          snap_grid.copy_from(*snap_src);  // same geometry: in place, no allocation
          snap_grid.clear_changes();
          snap_name_index = snapshot_index++;
          snap_pending.store(true, std::memory_order_release);
        } else {
          ++snapshots_skipped;
        }
      }
      if ((n_iter & 1023u) == 0) {
        const double rss = rss_mib(statm_fd);
        rss_max = std::max(rss_max, rss);
        if (rss_after_warmup == 0.0 && n_iter >= 1024) rss_after_warmup = rss;
      }
      if (!options.quiet && n_iter % 500 == 0 && n_iter > 0 && diag) {
        push_event(*ring, EventCode::kProgress, elapsed, ref.goal_index + 1, iter_ms, mean_ms);
      }
      // ---- time
      if (lockstep) {
        tr.advance_to(now + period);
      } else {
        next_tick += std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period));
        const auto wake = next_tick;
        if (wake > clock::now()) std::this_thread::sleep_until(wake);
        else next_tick = clock::now();  // overrun: do not try to catch up
      }
    }
    if (stop.load() && stop_reason.empty()) stop_reason = "signal";
  } catch (const std::exception& e) {
    error = e.what();
    stop_reason = "error: " + error;
  } catch (...) {
    error = "unknown exception";
    stop_reason = "error: unknown exception";
  }

  // ---- always: write everything (the writer logs the loop's last events
  // first, so the log stays in order), stop the transport
  stop_writer();
  if (!error.empty()) log->error(stop_reason);
  try { tr.stop(); } catch (const std::exception& e) { log->error(fmt::format("transport stop: {}", e.what())); }
  write_map_snapshot("map_final.grid");

  result.ok = error.empty();
  result.error = error;
  result.stop_reason = stop_reason;
  result.iterations = n_iter;
  try {
    for (const auto& m : tr.metrics()) result.metrics.push_back(m);
  } catch (...) {
  }
  const double sd = n_iter > 1 ? std::sqrt(m2_ms / static_cast<double>(n_iter - 1)) : 0.0;
  result.metrics.push_back({"mppi_ms_mean", mean_ms});
  result.metrics.push_back({"mppi_ms_std", sd});
  result.metrics.push_back({"mppi_ms_max", max_ms});
  result.metrics.push_back({"iterations", static_cast<double>(n_iter)});
  result.metrics.push_back({"rejected_states", static_cast<double>(rejected_states)});
  result.metrics.push_back({"rejected_goals", static_cast<double>(rejected_goals)});
  result.metrics.push_back({"failsafe_engagements", static_cast<double>(failsafe_engaged)});
  result.metrics.push_back({"failsafe_cycles", static_cast<double>(failsafe_cycles)});
  result.metrics.push_back({"all_rejected_iterations", static_cast<double>(all_rejected_iters)});
  result.metrics.push_back({"rejected_rollouts_total", static_cast<double>(opt.diagnostics().rejected_total)});
  result.metrics.push_back({"out_of_order_states", static_cast<double>(out_of_order)});
  result.metrics.push_back({"duplicate_states", static_cast<double>(duplicates)});
  result.metrics.push_back({"plugin_errors", static_cast<double>(plugin_errors)});
  result.metrics.push_back({"clock_backwards", static_cast<double>(clock_backwards)});
  const double rss_end = rss_mib(statm_fd);
  result.metrics.push_back({"rss_start_mib", rss_start});
  result.metrics.push_back({"rss_after_warmup_mib", rss_after_warmup});
  result.metrics.push_back({"rss_end_mib", rss_end});
  result.metrics.push_back({"rss_max_mib", std::max(rss_max, rss_end)});
  result.metrics.push_back({"timing_rows_dropped", static_cast<double>(ring->dropped())});  // rows and events
  result.metrics.push_back({"map_snapshots_skipped", static_cast<double>(snapshots_skipped)});
  result.metrics.push_back({"map_notifications", static_cast<double>(map_watch.notifications())});
  result.metrics.push_back({"wall_time_s", std::chrono::duration<double>(clock::now() - wall_start).count()});
  if (!out.empty()) {
    std::string why;
    if (!write_summary((fs::path(out) / "summary.json").string(), result, config.effective_json, &why))
      log->error(why);
  }
  return result;
}

bool write_summary(const std::string& path, const RunResult& result, const std::string& config_json,
                   std::string* error) {
  nlohmann::ordered_json j;
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const auto& m : result.metrics) {
    if (std::isfinite(m.value)) { j[m.key] = m.value; metrics[m.key] = m.value; }
    else { j[m.key] = nullptr; metrics[m.key] = nullptr; }
  }
  j["stop_reason"] = result.stop_reason;
  j["ok"] = result.ok;
  if (!result.error.empty()) j["error"] = result.error;
  j["metrics"] = metrics;
  try {
    j["config"] = config_json.empty() ? nlohmann::ordered_json::object() : nlohmann::ordered_json::parse(config_json);
  } catch (...) {
    j["config"] = config_json;
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    if (!f) {
      if (error) *error = fmt::format("cannot write '{}'", tmp);
      return false;
    }
    f << j.dump(2) << "\n";
    if (!f.good()) {
      if (error) *error = fmt::format("write to '{}' failed", tmp);
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    if (error) *error = fmt::format("cannot rename '{}' to '{}': {}", tmp, path, ec.message());
    return false;
  }
  return true;
}

}  // namespace mppi
