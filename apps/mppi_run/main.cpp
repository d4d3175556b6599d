// mppi_run: run an MPPI pipeline described in YAML.
//   mppi_run CONFIG [--check] [--set a.b=v]... [--output DIR] [--seed S]
//            [--trials N --jobs J] [--duration SEC] [--backend cpu|cuda|auto] [--no-plots] [--quiet]
#include <unistd.h>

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
#include "mppi/executive.hpp"
#include "figures.hpp"
#include "trials.hpp"

namespace fs = std::filesystem;

namespace {

std::string self_path(const char* argv0) {
  std::error_code ec;
  auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(argv0) : p.string();
}

void print_summary(const mppi::RunResult& r, const std::string& out) {
  auto get = [&](const char* k) -> double {
    for (const auto& m : r.metrics)
      if (m.key == k) return m.value;
    return NAN;
  };
  std::printf("stop: %s\n", r.stop_reason.c_str());
  const char* keys[] = {"n_collisions", "completion_percent", "time_s",       "distance_m",
                        "mean_speed_mps", "energy_wh",       "mppi_ms_mean", "mppi_ms_std"};
  for (const char* k : keys) {
    const double v = get(k);
    if (!std::isnan(v)) std::printf("  %-20s %10.3f\n", k, v);
  }
  std::printf("  %-20s %10.0f\n", "iterations", static_cast<double>(r.iterations));
  if (!out.empty()) std::printf("outputs: %s (summary.json, trajectory.csv, timing.csv, *.png)\n", out.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run an MPPI pipeline described in YAML"};
  std::string config;
  bool check = false, quiet = false, no_plots = false;
  std::vector<std::string> sets;
  std::string output, backend, faults;
  long long seed = -1;
  int trials = 1, jobs = 0;
  double duration = -1.0;
  app.add_option("config", config, "pipeline YAML file")->required();
  app.add_flag("--check", check, "validate the configuration and build the pipeline, then exit");
  app.add_option("--set", sets, "override a key: --set controller.rollouts=1024 (repeatable)");
  app.add_option("--output,-o", output, "output folder (overrides run.output)");
  app.add_option("--seed", seed, "trial seed (wind, noise, model error and controller noise)");
  app.add_option("--trials", trials, "number of trials (seeds S, S+1, ...)")->check(CLI::PositiveNumber);
  app.add_option("--jobs,-j", jobs, "trials run at a time (0 = number of cores)")->check(CLI::NonNegativeNumber);
  app.add_option("--duration", duration, "stop after this many seconds of run time");
  app.add_option("--backend", backend, "shortcut for --set controller.backend=...")
      ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  app.add_option("--faults", faults, "fault-injection soak: period=S,seed=N,kinds=dropout+late+reorder+duplicate+nan+"
                 "map_stall+throw+clock_jump,length=S");
  app.add_flag("--no-plots", no_plots, "do not make the PNG figures");
  app.add_flag("--quiet,-q", quiet, "less output");
  CLI11_PARSE(app, argc, argv);

  if (!backend.empty()) sets.push_back("controller.backend=" + backend);
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::load_pipeline(config, sets);
  } catch (const mppi::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", config.c_str(), e.what());
    return 2;
  }

  if (trials > 1) {
    mppi_run::TrialOptions o;
    o.self = self_path(argv[0]);
    o.base_args.push_back(config);
    for (const auto& s : sets) { o.base_args.push_back("--set"); o.base_args.push_back(s); }
    if (!faults.empty()) { o.base_args.push_back("--faults"); o.base_args.push_back(faults); }
    if (duration >= 0) { o.base_args.push_back("--duration"); o.base_args.push_back(fmt::format("{}", duration)); }
    o.base_args.push_back("--no-plots");
    o.output = !output.empty() ? output : (!cfg.run.output.empty() ? cfg.run.output : "out/trials");
    o.trials = trials;
    o.seed = seed >= 0 ? seed : cfg.controller.seed;
    o.jobs = jobs > 0 ? jobs : std::max(1u, std::thread::hardware_concurrency());
    o.quiet = quiet;
    const int rc = mppi_run::run_trials(o);
    if (!no_plots && cfg.run.plots) mppi::apps::make_figures((fs::path(o.output) / "trial_000").string(), true, "mppi_run");
    return rc;
  }

  mppi::ExecutiveOptions eo;
  eo.output_dir = output;
  eo.seed = seed;
  eo.duration = duration;
  eo.quiet = quiet;
  eo.faults = faults;
  eo.write_outputs = !check;  // --check writes nothing
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  if (!exec) {
    std::fprintf(stderr, "%s: %s\n", config.c_str(), error.c_str());
    return 3;
  }
  if (check) {
    std::printf("%s: OK\n", config.c_str());
    return 0;
  }
  const mppi::RunResult r = exec->run();
  const std::string out = !output.empty() ? output : cfg.run.output;  // relative to the working directory
  exec.reset();  // plugins (and their libraries) go before the plots run
  if (!quiet || !r.ok) print_summary(r, out);
  if (!out.empty() && cfg.run.plots && !no_plots && r.iterations > 0) mppi::apps::make_figures(out, quiet, "mppi_run");
  if (!r.ok) {
    std::fprintf(stderr, "%s: run failed: %s\n", config.c_str(), r.error.c_str());
    return 4;
  }
  return r.stop_reason == "signal" ? 130 : 0;
}
