// mppi/executive.hpp - the control loop around a built pipeline.
//
// One cycle: state in -> failsafe check -> mission/reference -> map update ->
// optimizer (sample, roll out, cost, weights, update, smooth) -> command out ->
// shift -> diagnostics. With a simulated-clock transport the executive steps
// the world in lock-step (transport->advance_to()); with a wall-clock
// transport it paces itself on the steady clock at controller.rate.
//
// Outputs (when an output folder is set), all complete even when the run is
// stopped by SIGINT/SIGTERM or by an error:
//   summary.json   metrics of the transport, mppi_ms_mean/std, status, stop reason, config
//   timing.csv     one row per iteration: stage times [ms], ESS, costs, failsafe
//   maps/world.grid, maps/map_<NNNN>.grid, maps/map_final.grid (MPPIGRID text)
//   world_primitives.txt (exact obstacles, when the world has geometry)
// Rows and the loop's rare events (failsafe engaged/released, plugin errors,
// goals, progress) are handed from the loop to a writer thread through a
// preallocated ring of fixed-size records; the writer writes timing.csv and
// logs the events: the loop itself does no I/O, formatting, allocation or
// locking for them. Any change of the controller's map (map source,
// transport) is passed to Optimizer::map_changed() before the next iteration.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/registry.hpp"
#include "mppi/run_observer.hpp"
#include "mppi/runtime_parameters.hpp"
#include "mppi/transport.hpp"

namespace mppi {

struct ExecutiveOptions {
  std::string output_dir;          ///< overrides run.output when non-empty
  std::int64_t seed = -1;          ///< trial seed; -1 = controller.seed
  double duration = -1.0;          ///< overrides run.duration when >= 0
  bool handle_signals = true;      ///< install SIGINT/SIGTERM handlers for the run
  bool quiet = false;              ///< no progress lines on stderr
  /// false (mppi_run --check): no output folder is made and no plugin is given
  /// one, so nothing is written or truncated there.
  bool write_outputs = true;
  /// false: the registry does not search the build tree this core was built
  /// in (an installed program searches its own prefix, not its origin).
  bool use_build_tree = true;
  Logger* logger = nullptr;        ///< default: stderr logger
  /// Fault injection for soak tests, e.g. "period=3,seed=1,kinds=dropout+nan"
  /// (the fault_injection decorators, plugins/transport/fault_injection); empty = off.
  std::string faults;
  /// Receive every iteration on the writer thread (mppi/run_observer.hpp):
  /// the MCAP recorder and the live Foxglove server (libs/run_record).
  std::vector<std::shared_ptr<RunObserver>> observers;
};

/// How a run ended: summary.json's "status" and the process exit code
/// (run_exit_code(); the table is in docs/robustness.md, "Exit codes", and
/// in `mppi_run --help`).
enum class RunStatus {
  kCompleted,       ///< "completed": the mission's last goal, or the transport ended the run (exit 0)
  kDuration,        ///< "duration": run.duration elapsed (exit 0)
  kCollision,       ///< "collision": the simulator ended the run on a collision (exit 0: a mission outcome)
  kMissionTimeout,  ///< "mission_timeout": mission.timeout elapsed before the last goal (exit 0)
  kMissionFailed,   ///< "mission_failed": the reference provider gave the mission up (ReferenceProvider::mission_failed(); exit 0)
  kError,           ///< "error": an exception or persistently failing plugin ended the run (exit 4)
  kDiverged,        ///< "diverged": the simulated state became non-finite (exit 5)
  kPartnerLost,     ///< "partner_lost": the lock-step partner's clock stopped (exit 6)
  kCrashed,         ///< "crashed": a fatal signal (written by the crash reporter; exit 7)
  kStopped,         ///< "stopped": SIGINT/SIGTERM (exit 130)
};
const char* run_status_name(RunStatus s);
/// False for error, diverged, partner_lost and crashed: summary.json's "ok".
inline bool run_status_ok(RunStatus s) {
  return s != RunStatus::kError && s != RunStatus::kDiverged && s != RunStatus::kPartnerLost &&
         s != RunStatus::kCrashed;
}
/// The process exit code of a run that ended with `s`.
int run_exit_code(RunStatus s);
/// The status for a stop reason: "duration", "signal", "mission timeout",
/// "collision", "mission failed: ...", a transport's reason ("... non-finite ...", "... diverged ...":
/// diverged; "lock-step: ...": partner lost; "error: ...": error), anything
/// else completed.
RunStatus classify_stop(const std::string& stop_reason);

/// Exit codes of mppi_run, mppi_sim and mppi_run --trials besides run_exit_code().
namespace exit_code {
constexpr int kOk = 0;
constexpr int kTrialsFailed = 1;   ///< --trials: a trial exited with a code other than 0
constexpr int kConfig = 2;         ///< bad YAML, bad command line value, output folder refused
constexpr int kBuild = 3;          ///< the pipeline could not be built (plugins, maps, transport)
constexpr int kError = 4;
constexpr int kDiverged = 5;
constexpr int kPartnerLost = 6;
constexpr int kCrashed = 7;
constexpr int kStopped = 130;
}  // namespace exit_code

struct RunResult {
  bool ok = false;                 ///< false: the run did not end as planned (status error, diverged, partner_lost, crashed)
  RunStatus status = RunStatus::kError;
  std::string stop_reason;         ///< "mission complete", "collision", "duration", "signal", "error: ..."
  std::string error;
  std::vector<Metric> metrics;     ///< what summary.json holds (numbers)
  std::uint64_t iterations = 0;
};

/// Logs to stderr with a level prefix; thread-safe; never used in the hot path.
class StderrLogger : public Logger {
 public:
  explicit StderrLogger(Level min_level = Level::kInfo) : min_(min_level) {}
  void log(Level level, const std::string& message) override;
  static Level parse(const std::string& name);  ///< debug|info|warn|error
 private:
  Level min_;
};

class Executive {
 public:
  /// Builds the pipeline (plugins, maps, transport, optimizer). Null + one
  /// line in *error on failure.
  static std::unique_ptr<Executive> create(const PipelineConfig& config, const ExecutiveOptions& options,
                                           std::string* error);
  ~Executive();
  /// Runs until the transport finishes, the duration elapses, a stop is
  /// requested or an error occurs; always writes the outputs.
  RunResult run();
  /// Async-signal-safe.
  void request_stop();

  /// Changes a dynamic plugin parameter (RuntimeParameters::set_yaml(): the
  /// same validation as the YAML loader), between two control cycles while
  /// run() is looping, at once otherwise. Thread-safe; waits at most
  /// `timeout_s` for the loop. False + one-line reason, nothing changed.
  bool set_parameter(const std::string& name, const std::string& yaml_value, std::string* why,
                     double timeout_s = 2.0);
  /// Every plugin parameter of the pipeline (names, declarations, current values).
  const RuntimeParameters& parameters() const;

  /// One plugin instance of the built pipeline and the library it came from (run manifests).
  struct PluginRecord {
    std::string instance;  ///< key path, e.g. "costs.goal", "transport.decorators[0]"
    std::string role;
    std::string plugin;
    std::string library;   ///< absolute path ("" when the registry does not know it)
    std::string version;
  };
  /// Every instance: dynamics, sampler, smoother, costs, world, map (and its
  /// decorators), reference, transport (and its decorators).
  std::vector<PluginRecord> plugins() const;
  /// The same for a pipeline built elsewhere (build_pipeline: mppi_sim) from
  /// `config` with plugins from `registry`.
  static std::vector<PluginRecord> plugin_records(const PipelineConfig& config, const Registry& registry);
  /// The configuration the run uses (with the trial seed and --faults applied).
  const PipelineConfig& config() const;

 private:
  Executive();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes summary.json: {"metrics": {...}, "<metric>": value (top level too, for the
/// keys scripts read), "status": run_status_name(), "stop_reason": ..., "ok": ...,
/// "config": <effective_json>, ...}. Atomic
/// (written to a temporary file, then renamed). Used by mppi_run and mppi_sim.
bool write_summary(const std::string& path, const RunResult& result, const std::string& config_json,
                   std::string* error);

}  // namespace mppi
