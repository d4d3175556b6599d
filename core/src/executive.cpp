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
#include <functional>
#include <iostream>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/crash_report.hpp"
#include "mppi/executive_controls.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"
#include "mppi/voxel_grid.hpp"
#include "executive/failsafe_policy.hpp"
#include "executive/map_stage.hpp"
#include "executive/reference_stage.hpp"
#include "executive/run_recorder.hpp"
#include "executive/run_statistics.hpp"
#include "executive/state_gate.hpp"
#include "loop_records.hpp"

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
  set_stop_requested(true);  // ends the plugins' blocking waits too (lock-step)
  if (Executive* e = g_active.load()) e->request_stop();
}

}  // namespace

struct Executive::Impl {
  PipelineConfig config;
  ExecutiveOptions options;
  std::unique_ptr<StderrLogger> own_logger;
  Logger* log = nullptr;
  std::unique_ptr<Registry> registry;
  std::unique_ptr<LoadedPipeline> p;
  std::atomic<bool> stop{false};
  std::string out;  // output folder ("" = none)
  double duration = 0.0;
  RunResult loop();

  // Parameter changes handed to the loop: a caller fills `request` under
  // `request_mu` and raises `request_pending`; the loop, between two cycles,
  // sees the flag (an atomic load, no lock otherwise), applies it under the
  // mutex and signals `request_done`.
  struct ParameterRequest {
    std::string name, value, why;
    bool done = false, ok = false;
    std::function<bool(std::string*)> fn;  // run_between_cycles(); set_parameter() when empty
  };
  std::mutex callers_mu;  // one caller at a time
  std::mutex request_mu;
  std::condition_variable request_done;
  ParameterRequest request;
  std::atomic<bool> request_pending{false};
  std::atomic<bool> looping{false};
  void apply_pending_parameter() {
    std::lock_guard<std::mutex> lk(request_mu);
    if (!request_pending.load(std::memory_order_acquire)) return;
    request.ok = request.fn ? request.fn(&request.why)
                            : p->parameters.set_yaml(request.name, request.value, &request.why);
    request.done = true;
    request_pending.store(false, std::memory_order_release);
    request_done.notify_all();
  }
  bool run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why, double timeout_s);

  // What the transport sees of the executive (ExecutiveControls).
  struct Controls final : ExecutiveControls {
    Impl* impl = nullptr;
    ControllerSettings settings;  // the configured values, bound to `declared`
    ParameterDeclarer declared;
    RuntimeParameters& parameters() override { return impl->p->parameters; }
    const std::vector<std::unique_ptr<ParamSpec>>& controller_settings() const override { return declared.specs(); }
    bool run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why,
                            double timeout_s) override {
      return impl->run_between_cycles(fn, why, timeout_s);
    }
  };
  Controls controls;
};

Executive::Executive() : impl_(std::make_unique<Impl>()) {}
Executive::~Executive() {
  if (g_active.load() == this) g_active.store(nullptr);
  // The transport stops using the controls before they go.
  if (impl_->p && impl_->p->transport && impl_->controls.impl) impl_->p->transport->attach_controls(nullptr);
}

void Executive::request_stop() { impl_->stop.store(true); }

const RuntimeParameters& Executive::parameters() const { return impl_->p->parameters; }

const PipelineConfig& Executive::config() const { return impl_->config; }

std::vector<Executive::PluginRecord> Executive::plugins() const {
  return plugin_records(impl_->config, *impl_->registry);
}

std::vector<Executive::PluginRecord> Executive::plugin_records(const PipelineConfig& c, const Registry& registry) {
  std::vector<PluginRecord> out;
  auto add = [&](const InstanceConfig& ic, const std::string& key) {
    if (!ic.present || ic.plugin.empty()) return;
    PluginRecord r;
    r.instance = key.empty() ? ic.key_path : key;
    r.role = ic.role;
    r.plugin = ic.plugin;
    if (const PluginInfo* info = registry.find(ic.plugin)) {
      r.library = info->library;
      r.version = info->version;
    }
    out.push_back(std::move(r));
  };
  auto with_decorators = [&](const InstanceConfig& ic) {
    add(ic, ic.role);
    for (std::size_t i = 0; i < ic.decorators.size(); ++i)
      add(ic.decorators[i], fmt::format("{}.decorators[{}]", ic.role, i));
  };
  add(c.dynamics, "dynamics");
  add(c.sampler, "sampler");
  add(c.smoother, "smoother");
  add(c.parameterization, "parameterization");
  for (const auto& k : c.costs) add(k, "costs." + k.name);
  add(c.world, "world");
  with_decorators(c.map);
  add(c.reference, "reference");
  with_decorators(c.transport);
  return out;
}

bool Executive::set_parameter(const std::string& name, const std::string& yaml_value, std::string* why,
                              double timeout_s) {
  Impl& I = *impl_;
  bool applied = false;
  const bool ok = I.run_between_cycles(
      [&](std::string* w) {
        applied = true;
        return I.p->parameters.set_yaml(name, yaml_value, w);
      },
      why, timeout_s);
  if (!ok && !applied && why) *why = name + ": " + *why;  // the loop did not take it
  return ok;
}

bool Executive::Impl::run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why,
                                         double timeout_s) {
  std::string ignored;
  std::string& w = why ? *why : ignored;
  std::lock_guard<std::mutex> caller(callers_mu);
  std::unique_lock<std::mutex> lk(request_mu);
  if (!looping.load(std::memory_order_acquire)) return fn(&w);
  request = ParameterRequest{"", "", "", false, false, fn};
  request_pending.store(true, std::memory_order_release);
  request_done.wait_for(lk, std::chrono::duration<double>(timeout_s), [&] {
    return request.done || !looping.load(std::memory_order_acquire);
  });
  if (!request.done) {
    request_pending.store(false, std::memory_order_release);
    request.fn = nullptr;
    if (!looping.load(std::memory_order_acquire)) return fn(&w);  // the loop ended meanwhile
    w = fmt::format("the control loop did not take the change within {:g} s", timeout_s);
    return false;
  }
  w = request.why;
  request.fn = nullptr;
  return request.ok;
}

namespace {

/// `--faults SPEC`: the fault injection decorators around the transport and
/// the map source (docs/robustness.md).
void add_fault_decorators(const std::string& spec, PipelineConfig* cfg) {
  std::string quoted;
  for (char c : spec) quoted += (c == '\'' ? std::string("''") : std::string(1, c));
  const std::string params = "{spec: '" + quoted + "'}";
  cfg->transport.decorators.push_back(make_instance("transport_decorator", "--faults", "fault_injection", params));
  if (cfg->map.present && cfg->world.present)
    cfg->map.decorators.push_back(make_instance("map_decorator", "--faults", "fault_map_stall", params));
}

}  // namespace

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
  I.out = !options.write_outputs ? std::string() : options.output_dir.empty() ? config.run.output : options.output_dir;
  I.duration = options.duration >= 0 ? options.duration : config.run.duration;
  if (!I.out.empty()) {
    std::error_code ec;
    fs::create_directories(I.out, ec);
    if (ec) {
      if (error) *error = fmt::format("cannot create output folder '{}': {}", I.out, ec.message());
      return nullptr;
    }
  }
  try {
    if (!options.faults.empty()) add_fault_decorators(options.faults, &I.config);
  } catch (const std::exception& ex) {
    if (error) *error = ex.what();
    return nullptr;
  }
  RegistryOptions ro;
  ro.plugin_paths = I.config.plugin_paths;
  ro.use_build_tree = options.use_build_tree;
  ro.logger = I.log;  // writable plugin folders and libraries are warned about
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
  I.controls.impl = &I;
  I.controls.settings = I.config.controller;
  I.controls.settings.declare(I.controls.declared);  // defaults = the configured values
  I.p->transport->attach_controls(&I.controls);
  if (!options.faults.empty()) I.log->info(fmt::format("fault injection on: {}", options.faults));
  return e;
}

RunResult Executive::run() {
  using SigHandler = void (*)(int);
  SigHandler old_int = nullptr, old_term = nullptr;
  if (impl_->options.handle_signals) {
    set_stop_requested(false);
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

namespace {

/// The collaborators of one run, each owning its part of the cycle.
struct Cycle {
  Cycle(LoadedPipeline& p, const ControllerSettings& cs, RunRecorder& rec)
      : tr(*p.transport), dyn(*p.dynamics), opt(*p.optimizer), cs(cs), rec(rec),
        gate(dyn, cs.state_timeout), failsafe(dyn, p.failsafe_mode, rec.ring()),
        reference(p.reference.get(), dyn, p.controller_map(), rec.ring()),
        map(p.map.get(), p.map_grid.get(), p.controller_map()), u_last(dyn.nu(), 0.f),
        reference_name(p.reference ? p.reference->instance_name() : std::string("reference")),
        map_name(p.map ? p.map->instance_name() : std::string("map")) {
    dyn.nominal_control(u_last.data());
  }
  Transport& tr;
  Dynamics& dyn;
  Optimizer& opt;
  const ControllerSettings& cs;
  RunRecorder& rec;
  StateGate gate;
  FailsafePolicy failsafe;
  ReferenceStage reference;
  MapStage map;
  RunStatistics stats;
  OdometryData odom;          // preallocated (short frame names stay in the small-string buffer)
  std::vector<float> u_last;  // the last command the optimizer sent (for Dynamics::observe)
  bool have_u_last = false;
  const std::string reference_name, map_name;  // for the crash reporter's slot
  std::uint64_t plugin_errors = 0, all_rejected = 0, clock_backwards = 0;
  int consecutive_errors = 0;

  /// Reference, map, observer, optimizer, command; fills the report's optimizer fields.
  void optimize(double elapsed, IterationReport* rep, StageTimes* st) {
    const float* x = gate.state();
    const Reference* refp = nullptr;
    {
      crash::CallScope in(reference_name, "ReferenceProvider::update");
      refp = &reference.update(tr, elapsed, x, odom);
    }
    const Reference& ref = *refp;
    opt.set_reference(ref);
    {
      crash::CallScope in(map_name, "MapSource::update");
      map.update(elapsed, x, dyn.pose(x), ref, opt);
    }
    {
      crash::CallScope in(dyn.instance_name(), "Dynamics::observe");
      dyn.observe(x, gate.last_time(), have_u_last ? u_last.data() : nullptr);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const float* u0 = opt.iterate(x);
    rep->iteration_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::copy(u0, u0 + u_last.size(), u_last.begin());
    have_u_last = true;
    CommandOut cmd;
    cmd.time = gate.last_time();
    cmd.computation_time = rep->iteration_ms * 1e-3;
    cmd.u = u_last.data();
    {
      crash::CallScope in(tr.instance_name(), "Transport::send_command");
      tr.send_command(cmd);
    }
    // For the transport's report (after the command went out, before the shift):
    // the optimal trajectory from x0 and the recorded rollouts (visualize_rollouts).
    const OptimizerDiagnostics& d = opt.diagnostics();
    if (d.all_rejected) ++all_rejected;
    rep->effective_sample_size = d.effective_sample_size;
    rep->min_cost = d.min_cost;
    rep->mean_cost = d.mean_cost;
    rep->nominal_states = opt.nominal_states();
    rep->rollout_states = cs.visualize_rollouts > 0 ? opt.rollout_states(&rep->rollout_count) : nullptr;
    if (!rep->rollout_states) rep->rollout_count = 0;
    opt.shift();
    *st = opt.last_times();
    stats.add_iteration(rep->iteration_ms);
    consecutive_errors = 0;
  }

  /// A plugin threw inside the cycle: the failsafe for this cycle; an error
  /// when it keeps failing (0.5 s of cycles: a persistent fault, not a glitch).
  void failed(const std::exception& e, double elapsed) {
    ++plugin_errors;
    if (++consecutive_errors == 1 || plugin_errors % 100 == 0)
      push_event(rec.ring(), EventCode::kCycleFailed, elapsed, 0, 0, 0, e.what());
    const int limit = std::max(1, static_cast<int>(cs.rate * 0.5));
    if (consecutive_errors > limit)
      throw std::runtime_error(fmt::format("{} consecutive cycles failed; last: {}", consecutive_errors, e.what()));
    opt.reset();
  }

  void append_metrics(std::vector<Metric>* m) const {
    stats.append(m);
    m->push_back({"rejected_states", static_cast<double>(gate.rejected())});
    m->push_back({"rejected_goals", static_cast<double>(reference.refused_goals())});
    m->push_back({"failsafe_engagements", static_cast<double>(failsafe.engagements())});
    m->push_back({"failsafe_cycles", static_cast<double>(failsafe.cycles())});
    m->push_back({"all_rejected_iterations", static_cast<double>(all_rejected)});
    m->push_back({"rejected_rollouts_total", static_cast<double>(opt.diagnostics().rejected_total)});
    m->push_back({"out_of_order_states", static_cast<double>(gate.out_of_order())});
    m->push_back({"duplicate_states", static_cast<double>(gate.duplicates())});
    m->push_back({"plugin_errors", static_cast<double>(plugin_errors)});
    m->push_back({"clock_backwards", static_cast<double>(clock_backwards)});
    stats.append_memory(m);
  }
};

}  // namespace

RunResult Executive::Impl::loop() {
  using clock = std::chrono::steady_clock;
  const ControllerSettings& cs = config.controller;
  RunRecorder rec(out, config.run, cs.failsafe, *log);
  Cycle c(*p, cs, rec);
  Transport& tr = c.tr;
  const double period = 1.0 / cs.rate;
  const bool lockstep = tr.clock_mode() == ClockMode::kSimulated;
  std::string stop_reason, error;
  // A fatal signal from here on leaves a summary.json saying so (crash_report.hpp).
  if (crash::installed() && !out.empty())
    crash::prepare_summary((fs::path(out) / "summary.json").string(), config.effective_json);
  if (!options.observers.empty()) {
    RunInfo info;
    info.config = &config;
    info.dynamics = &c.dyn;
    info.clock = tr.clock_mode();
    info.world = p->world_grid.get();
    info.output_dir = out;
    info.log = log;
    info.nx = c.dyn.nx();
    info.nu = c.dyn.nu();
    info.horizon = c.opt.horizon();
    info.rollouts = cs.visualize_rollouts;
    info.dt = cs.dt;
    rec.start_observers(options.observers, info);
  }
  rec.start(p->world_grid.get(), p->map ? p->controller_map() : nullptr, p->controller_map());
  c.opt.reset();
  const auto wall_start = clock::now();
  auto next_tick = wall_start;
  {
    // Under the request mutex: a change run at once by a caller (the loop was
    // not running yet) ends before the first cycle.
    std::lock_guard<std::mutex> lk(request_mu);
    looping.store(true, std::memory_order_release);
  }
  try {
    const std::string& tn = tr.instance_name();
    {
      crash::CallScope in(tn, "Transport::start");
      tr.start();
    }
    const double t_start = tr.now();
    double prev_now = t_start;
    c.gate.start(t_start);
    while (!stop.load()) {
      const auto cycle_begin = clock::now();
      const double now = [&] {
        crash::CallScope in(tn, "Transport::now");
        return tr.now();
      }();
      if (now < prev_now) ++c.clock_backwards;
      prev_now = now;
      const double elapsed = now - t_start;
      if (duration > 0 && elapsed >= duration) { stop_reason = "duration"; break; }
      std::string why;
      bool finished;
      {
        crash::CallScope in(tn, "Transport::finished");
        finished = tr.finished(&why);
      }
      if (finished) { stop_reason = why.empty() ? "transport finished" : why; break; }
      if (config.has_mission && config.mission.timeout > 0 && elapsed >= config.mission.timeout) {
        stop_reason = "mission timeout";  // whatever the transport (a simulator may end it first, with its metrics)
        break;
      }

      // ---- state in, failsafe
      const bool have_state = c.gate.accept(
          [&] {
            crash::CallScope in(tn, "Transport::latest_state");
            return tr.latest_state();
          }(),
          now);
      if (c.failsafe.update(have_state, elapsed, now - c.gate.last_time())) {
        c.opt.reset();
        c.dyn.reset_observer();
      }
      if (c.failsafe.engaged()) c.have_u_last = false;

      // ---- optimize (or the failsafe command)
      IterationReport rep;
      StageTimes st;
      bool ran = false;
      if (!c.failsafe.engaged()) {
        try {
          c.optimize(elapsed, &rep, &st);
          ran = true;
        } catch (const std::exception& e) {
          c.failed(e, elapsed);
        }
      }
      if (!ran) {
        crash::CallScope in(tn, "failsafe command (Dynamics::failsafe_control, Transport::send_command)");
        c.failsafe.send(tr, now, c.gate.state());
      }

      // ---- diagnostics
      const Reference& ref = c.reference.current();
      rep.iteration = c.stats.iterations();
      rep.time = elapsed;
      rep.failsafe_state = c.failsafe.engaged() ? 1 : 0;
      rep.reference = &ref;
      rep.horizon = c.opt.horizon();
      rep.nx = c.dyn.nx();
      {
        crash::CallScope in(tn, "Transport::report");
        tr.report(rep);
      }
      const TimingRow row{c.stats.iterations(), elapsed, st.sample, st.rollout, st.cost, st.update, st.smooth,
                          rep.iteration_ms, std::chrono::duration<double, std::milli>(clock::now() - cycle_begin).count(),
                          ran ? rep.effective_sample_size : 0.0, ran ? rep.min_cost : 0.0, ran ? rep.mean_cost : 0.0,
                          ran ? c.opt.diagnostics().lambda : 0.0, ran ? c.opt.diagnostics().rejected : 0,
                          rep.failsafe_state, ref.goal_index};
      rec.row(row);
      if (rec.observing())
        rec.observe(row, now, rep, ran, c.gate.state(), c.u_last.data(), ref,
                    ran ? c.opt.diagnostics().lambda : cs.lambda);
      rec.snapshot(elapsed);
      const std::uint64_t n = c.stats.iterations();
      if (!options.quiet && ran && n % 500 == 0 && n > 0)
        push_event(rec.ring(), EventCode::kProgress, elapsed, ref.goal_index + 1, rep.iteration_ms, c.stats.mean_ms());

      // ---- the reference provider may give the mission up (unreachable goal, recoveries exhausted)
      if (p->reference && p->reference->mission_failed(&why)) {
        stop_reason = "mission failed: " + why;
        break;
      }

      // ---- parameter changes, between two cycles
      if (request_pending.load(std::memory_order_acquire)) apply_pending_parameter();

      // ---- time
      if (lockstep) {
        crash::CallScope in(tn, "Transport::advance_to");
        tr.advance_to(now + period);
      } else {
        next_tick += std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(period));
        if (next_tick > clock::now()) sleep_until_or_stop(next_tick, stop);  // a signal ends the wait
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

  {
    std::lock_guard<std::mutex> lk(request_mu);
    looping.store(false, std::memory_order_release);
    request_done.notify_all();
  }

  // ---- always: write everything (the writer logs the loop's last events
  // first, so the log stays in order), stop the transport
  rec.finish(stop_reason);
  if (!error.empty()) log->error(stop_reason);
  try { tr.stop(); } catch (const std::exception& e) { log->error(fmt::format("transport stop: {}", e.what())); }

  RunResult result;
  result.stop_reason = stop_reason;
  result.status = error.empty() ? classify_stop(stop_reason) : RunStatus::kError;
  result.ok = run_status_ok(result.status);
  result.error = !error.empty() ? error : result.ok ? std::string() : stop_reason;
  result.iterations = c.stats.iterations();
  try {
    for (const auto& m : tr.metrics()) result.metrics.push_back(m);
    for (const MapSource* m : {p->world.get(), p->map.get()})
      if (m) for (const auto& x : m->metrics()) result.metrics.push_back(x);
    if (p->reference) for (const auto& x : p->reference->metrics()) result.metrics.push_back(x);
  } catch (...) {
  }
  c.append_metrics(&result.metrics);
  result.metrics.push_back({"timing_rows_dropped", static_cast<double>(rec.dropped())});  // rows and events
  result.metrics.push_back({"map_snapshots_skipped", static_cast<double>(rec.snapshots_skipped())});
  if (!options.observers.empty())
    result.metrics.push_back({"observer_records_dropped", static_cast<double>(rec.observations_dropped())});
  result.metrics.push_back({"map_notifications", static_cast<double>(c.map.notifications())});
  result.metrics.push_back({"wall_time_s", std::chrono::duration<double>(clock::now() - wall_start).count()});
  if (!out.empty()) {
    std::string why;
    if (!write_summary((fs::path(out) / "summary.json").string(), result, config.effective_json, &why))
      log->error(why);
  }
  crash::prepare_summary("", "");  // the run's own summary stays
  return result;
}

const char* run_status_name(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted: return "completed";
    case RunStatus::kDuration: return "duration";
    case RunStatus::kCollision: return "collision";
    case RunStatus::kMissionTimeout: return "mission_timeout";
    case RunStatus::kMissionFailed: return "mission_failed";
    case RunStatus::kError: return "error";
    case RunStatus::kDiverged: return "diverged";
    case RunStatus::kPartnerLost: return "partner_lost";
    case RunStatus::kCrashed: return "crashed";
    case RunStatus::kStopped: return "stopped";
  }
  return "error";
}

int run_exit_code(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted:
    case RunStatus::kDuration:
    case RunStatus::kCollision:
    case RunStatus::kMissionTimeout: return exit_code::kOk;
    case RunStatus::kMissionFailed: return exit_code::kOk;
    case RunStatus::kError: return exit_code::kError;
    case RunStatus::kDiverged: return exit_code::kDiverged;
    case RunStatus::kPartnerLost: return exit_code::kPartnerLost;
    case RunStatus::kCrashed: return exit_code::kCrashed;
    case RunStatus::kStopped: return exit_code::kStopped;
  }
  return exit_code::kError;
}

RunStatus classify_stop(const std::string& r) {
  auto has = [&](const char* w) { return r.find(w) != std::string::npos; };
  if (r == "duration") return RunStatus::kDuration;
  if (r == "signal") return RunStatus::kStopped;
  if (r == "mission timeout") return RunStatus::kMissionTimeout;
  if (r.rfind("mission failed", 0) == 0) return RunStatus::kMissionFailed;
  if (r == "collision") return RunStatus::kCollision;
  if (has("non-finite") || has("diverged")) return RunStatus::kDiverged;
  if (has("lock-step")) return RunStatus::kPartnerLost;
  if (r.rfind("error", 0) == 0) return RunStatus::kError;
  return RunStatus::kCompleted;
}

bool write_summary(const std::string& path, const RunResult& result, const std::string& config_json,
                   std::string* error) {
  nlohmann::ordered_json j;
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const auto& m : result.metrics) {
    if (std::isfinite(m.value)) { j[m.key] = m.value; metrics[m.key] = m.value; }
    else { j[m.key] = nullptr; metrics[m.key] = nullptr; }
  }
  j["status"] = run_status_name(result.status);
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
