// mppi_run: run an MPPI pipeline described in YAML.
//   mppi_run CONFIG [--check] [--set a.b=v]... [--output DIR] [--force] [--seed S]
//            [--trials N --jobs J] [--duration SEC] [--backend cpu|cuda|auto] [--no-plots] [--quiet]
//   mppi_run --replay RUN_DIR [--output DIR] [--force]
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/config.hpp"
#include "mppi/crash_report.hpp"
#include "mppi/executive.hpp"
#include "mppi/run_record/foxglove_live.hpp"
#include "mppi/run_record/mcap_recorder.hpp"
#include "figures.hpp"
#include "manifest.hpp"
#include "run_folder.hpp"
#include "trials.hpp"
#ifdef MPPI_RUN_MANAGED_NODE
#include "managed_node.hpp"
#endif

#ifndef MPPI_BUILD_BIN_DIR
#define MPPI_BUILD_BIN_DIR ""
#endif

namespace fs = std::filesystem;
namespace ec = mppi::exit_code;

namespace {

// docs/robustness.md, "Exit codes" holds the same table.
const char* const kExitCodes =
    "Exit codes (mppi_run, mppi_sim, mppi_run --trials; summary.json \"status\"):\n"
    "  0    the run ended as planned: completed, duration, collision, mission_timeout, mission_failed\n"
    "  1    --trials: a trial exited with a code other than 0 and 130 (trials.json: per trial)\n"
    "  2    bad configuration or command line value, or the output folder holds an earlier run\n"
    "  3    the pipeline could not be built (plugins, maps, transport)\n"
    "  4    error: an exception or a persistently failing plugin ended the run\n"
    "  5    diverged: the simulated state became non-finite\n"
    "  6    partner_lost: the lock-step partner's clock stopped\n"
    "  7    crashed: a fatal signal (the crash line names the plugin instance and method)\n"
    "  130  stopped: SIGINT or SIGTERM (--trials: trials not run are reported as stopped)\n";

std::string self_path(const char* argv0) {
  std::error_code e;
  auto p = fs::read_symlink("/proc/self/exe", e);
  return e ? std::string(argv0) : p.string();
}

/// An installed mppi_run does not search the build tree it was built in.
bool in_build_tree(const std::string& self) {
  if (std::string(MPPI_BUILD_BIN_DIR).empty()) return false;
  std::error_code e;
  return fs::equivalent(fs::path(self).parent_path(), MPPI_BUILD_BIN_DIR, e);
}

void print_summary(const mppi::RunResult& r, const std::string& out, bool plots) {
  auto get = [&](const char* k) -> double {
    for (const auto& m : r.metrics)
      if (m.key == k) return m.value;
    return NAN;
  };
  std::printf("stop: %s (status %s)\n", r.stop_reason.c_str(), mppi::run_status_name(r.status));
  const char* keys[] = {"n_collisions", "completion_percent", "time_s",       "distance_m",
                        "mean_speed_mps", "energy_wh",       "mppi_ms_mean", "mppi_ms_std"};
  for (const char* k : keys) {
    const double v = get(k);
    if (!std::isnan(v)) std::printf("  %-20s %10.3f\n", k, v);
  }
  std::printf("  %-20s %10.0f\n", "iterations", static_cast<double>(r.iterations));
  if (!out.empty())
    std::printf("outputs: %s (run.yaml, summary.json, trajectory.csv, timing.csv%s%s)\n", out.c_str(),
                fs::exists(fs::path(out) / "run.mcap") ? ", run.mcap" : "", plots ? ", *.png" : "");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run an MPPI pipeline described in YAML"};
  app.footer(kExitCodes);
  std::string config, replay;
  bool check = false, quiet = false, no_plots = false, force = false;
  std::vector<std::string> sets;
  std::string output, backend, faults, seed, duration;
  int trials = 1, jobs = 0;
  app.add_option("config", config, "pipeline YAML file");
  app.add_option("--replay", replay, "run again what RUN_DIR/run.yaml records (configuration, seed, faults); "
                 "writes RUN_DIR/replay unless --output");
  app.add_flag("--check", check, "validate the configuration and build the pipeline, then exit");
  app.add_option("--set", sets, "override a key: --set controller.rollouts=1024 (repeatable)");
  app.add_option("--output,-o", output, "output folder (overrides run.output)");
  app.add_flag("--force", force, "replace an earlier run in the output folder (only its files are removed)");
  app.add_option("--seed", seed, "trial seed (controller.seed: wind, noise, model error and controller noise)")
      ->type_name("INT");
  app.add_option("--trials", trials, "number of trials (seeds S, S+1, ...)")->check(CLI::PositiveNumber);
  app.add_option("--jobs,-j", jobs, "trials run at a time (0 = number of cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--duration", duration, "stop after this many seconds of run time (run.duration)")
      ->type_name("SECONDS");
  app.add_option("--backend", backend, "shortcut for --set controller.backend=...")
      ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  app.add_option("--faults", faults, "fault-injection soak: period=S,seed=N,kinds=dropout+late+reorder+duplicate+nan+"
                 "map_stall+throw+clock_jump,length=S");
  app.add_flag("--no-plots", no_plots, "do not make the PNG figures");
  app.add_flag("--quiet,-q", quiet, "less output");
  CLI11_PARSE(app, argc, argv);
  if (config.empty() == replay.empty()) {
    std::fprintf(stderr, "mppi_run: give a pipeline YAML file or --replay RUN_DIR (one of them)\n");
    return ec::kConfig;
  }

  // --seed, --duration and --backend are the YAML keys they stand for, validated the same way.
  if (!backend.empty()) sets.push_back("controller.backend=" + backend);
  if (!seed.empty()) sets.push_back("controller.seed=" + seed);
  if (!duration.empty()) sets.push_back("run.duration=" + duration);
  mppi::PipelineConfig cfg;
  mppi::apps::Manifest earlier;
  std::string error;
  if (!replay.empty()) {
    if (!mppi::apps::read_manifest(replay, &earlier, &error)) {
      std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
      return ec::kConfig;
    }
    if (earlier.program != "mppi_run") {
      std::fprintf(stderr, "mppi_run: %s/run.yaml: written by %s, not mppi_run; run its command_line again\n",
                   replay.c_str(), earlier.program.c_str());
      return ec::kConfig;
    }
    if (earlier.trial_seeds.size() > 1) {
      std::fprintf(stderr, "mppi_run: %s/run.yaml: a --trials run; replay one trial: --replay %s/trial_NNN\n",
                   replay.c_str(), replay.c_str());
      return ec::kConfig;
    }
    if (faults.empty()) faults = earlier.faults;
    if (output.empty()) output = (fs::path(replay) / "replay").string();
    config = earlier.config_file;
  }
  try {
    // A replay parses the recorded configuration as if it were the original file
    // (relative paths in it resolve where they did).
    cfg = replay.empty() ? mppi::load_pipeline(config, sets)
                         : mppi::parse_pipeline(earlier.config_yaml, earlier.config_file, sets);
  } catch (const mppi::ConfigError& e) {
    const std::string& where = e.mark().file;
    const char* option = where == "--set controller.seed" ? "--seed" : where == "--set run.duration" ? "--duration"
                       : where == "--set controller.backend" ? "--backend" : nullptr;
    if (option)
      std::fprintf(stderr, "mppi_run: %s: %s: %s\n", option, e.key_path().c_str(), e.cause().c_str());
    else
      std::fprintf(stderr, "%s\n", e.what());
    return ec::kConfig;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", config.c_str(), e.what());
    return ec::kConfig;
  }

  const std::string self = self_path(argv[0]);
  mppi::apps::Manifest man;
  man.command_line.assign(argv, argv + argc);
  {
    std::error_code e;
    man.working_directory = fs::current_path(e).string();
  }
  man.config_file = cfg.file;
  man.faults = faults;
  man.backend = cfg.controller.backend == mppi::BackendChoice::kCpu ? "cpu" : "cuda or auto";

  if (trials > 1) {
    mppi_run::TrialOptions o;
    o.self = self;
    o.base_args.push_back(config);
    for (const auto& s : sets)
      if (s.rfind("controller.seed=", 0) != 0) { o.base_args.push_back("--set"); o.base_args.push_back(s); }
    if (!faults.empty()) { o.base_args.push_back("--faults"); o.base_args.push_back(faults); }
    o.base_args.push_back("--no-plots");
    o.output = !output.empty() ? output : (!cfg.run.output.empty() ? cfg.run.output : "out/trials");
    o.trials = trials;
    o.seed = cfg.controller.seed;
    o.jobs = jobs > 0 ? jobs : std::max(1u, std::thread::hardware_concurrency());
    o.quiet = quiet;
    if (!mppi::apps::prepare_output(o.output, force, &error)) {
      std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
      return ec::kConfig;
    }
    man.seed = o.seed;
    man.config_yaml = cfg.effective_yaml;
    for (int i = 0; i < trials; ++i) man.trial_seeds.push_back(o.seed + i);
    {
      std::error_code e;
      fs::create_directories(o.output, e);
    }
    if (!mppi::apps::write_manifest(o.output, man, &error)) std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
    const int rc = mppi_run::run_trials(o);
    if (!no_plots && cfg.run.plots) mppi::apps::make_figures((fs::path(o.output) / "trial_000").string(), true, "mppi_run");
    return rc;
  }

  const std::string out = !output.empty() ? output : cfg.run.output;  // relative to the working directory
#ifdef MPPI_RUN_MANAGED_NODE
  // A managed ROS 2 node (transport dds, lifecycle: true): configure builds the pipeline (managed_node.hpp).
  if (!check && replay.empty()) {
    bool managed = false;
    try {
      managed = mppi_run::is_managed_node(cfg, in_build_tree(self), &error);
    } catch (const mppi::ConfigError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return ec::kConfig;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: transport: %s\n", config.c_str(), e.what());
      return ec::kBuild;
    }
    if (!error.empty()) {
      std::fprintf(stderr, "%s: transport: %s\n", config.c_str(), error.c_str());
      return ec::kBuild;
    }
    if (managed) {
      if (!out.empty() && !mppi::apps::prepare_output(out, force, &error)) {
        std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
        return ec::kConfig;
      }
      if (!mppi::crash::install("mppi_run", &error))
        std::fprintf(stderr, "mppi_run: crash reporter not installed: %s\n", error.c_str());
      if (!out.empty()) {
        man.seed = cfg.controller.seed;
        man.config_yaml = cfg.effective_yaml;
        std::error_code e;
        fs::create_directories(out, e);
        if (!mppi::apps::write_manifest(out, man, &error)) std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
      }
      mppi_run::ManagedNodeOptions mo;
      mo.config = config;
      mo.sets = sets;
      mo.executive.output_dir = output;
      mo.executive.quiet = quiet;
      mo.executive.faults = faults;
      mo.executive.use_build_tree = in_build_tree(self);
      if (cfg.run.record != "none")
        mo.executive.observers.push_back(std::make_shared<mppi::run_record::McapRecorder>(cfg.run.record));
      if (cfg.run.foxglove.enabled)
        mo.executive.observers.push_back(std::make_shared<mppi::run_record::FoxgloveLive>(cfg.run.foxglove));
      return mppi_run::run_managed_node(cfg, mo);
    }
  }
#endif
  if (!check && !out.empty() && !mppi::apps::prepare_output(out, force, &error)) {
    std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
    return ec::kConfig;
  }
  if (!check && !mppi::crash::install("mppi_run", &error))
    std::fprintf(stderr, "mppi_run: crash reporter not installed: %s\n", error.c_str());

  mppi::ExecutiveOptions eo;
  eo.output_dir = output;
  eo.quiet = quiet;
  eo.faults = faults;
  eo.write_outputs = !check;  // --check writes nothing
  eo.use_build_tree = in_build_tree(self);
  if (!check && cfg.run.record != "none")
    eo.observers.push_back(std::make_shared<mppi::run_record::McapRecorder>(cfg.run.record));
  if (!check && cfg.run.foxglove.enabled)
    eo.observers.push_back(std::make_shared<mppi::run_record::FoxgloveLive>(cfg.run.foxglove));
  auto exec = mppi::Executive::create(cfg, eo, &error);
  if (!exec) {
    // Errors that already name the file (file:line:col) are printed as they are.
    if (error.rfind(cfg.file, 0) == 0 || error.rfind(config, 0) == 0)
      std::fprintf(stderr, "%s\n", error.c_str());
    else
      std::fprintf(stderr, "%s: %s\n", config.c_str(), error.c_str());
    return ec::kBuild;
  }
  if (check) {
    std::printf("%s: OK\n", config.c_str());
    return ec::kOk;
  }
  if (!out.empty()) {
    man.seed = exec->config().controller.seed;
    man.config_yaml = cfg.effective_yaml;
    man.plugins = exec->plugins();
    if (!mppi::apps::write_manifest(out, man, &error)) std::fprintf(stderr, "mppi_run: %s\n", error.c_str());
  }
  const mppi::RunResult r = exec->run();
  exec.reset();  // plugins (and their libraries) go before the plots run
  const bool plots = !out.empty() && cfg.run.plots && !no_plots && r.iterations > 0;
  if (!quiet || !r.ok) print_summary(r, out, plots);
  if (plots) mppi::apps::make_figures(out, quiet, "mppi_run");
  if (!r.ok) std::fprintf(stderr, "%s: run failed (%s): %s\n", config.c_str(), mppi::run_status_name(r.status),
                          r.error.c_str());
  return mppi::run_exit_code(r.status);
}
