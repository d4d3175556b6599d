// mppi_bench - times the optimizer alone (no simulator) for a pipeline YAML.
//
//   mppi_bench CONFIG.yaml [--backend cpu|cuda|auto] [--rollouts K] [--horizon T]
//              [--threads N] [--iterations N] [--warmup N] [--json FILE] [--set k=v]...
//              [--sampler gaussian|colored|nln|mixture]
//              [--parameterization none|direct|smooth|spline-linear|spline-cubic] [--knots N]
//
// --sampler and --parameterization replace the config's sampler and
// parameterisation by a preset (variant_overrides() below: the settings are
// derived from the config's sampler sigma, so that every variant runs on the
// same problem); --set values given as well are applied after them.
//
// Builds the pipeline without its transport (mppi::build_pipeline), sets the
// reference to the mission's first goal, and starts from the mission's start
// pose (state_from_odometry) or the zero state. Then runs `warmup` untimed and
// `iterations` timed control cycles (iterate + shift from the same state) and
// prints median, p10, p90, min and max per stage (the optimizer's StageTimes)
// and per full iteration (steady clock around iterate()). --json writes the
// same figures plus the machine facts. SIGINT stops early; the results of the
// iterations done so far are still printed and written.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/config.hpp"
#include "mppi/pipeline.hpp"
#include "mppi/registry.hpp"

#ifndef MPPI_BUILD_TYPE
#define MPPI_BUILD_TYPE "unknown"
#endif

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

class StderrLogger : public mppi::Logger {
 public:
  void log(Level level, const std::string& m) override {
    if (level == Level::kDebug) return;
    std::fprintf(stderr, "mppi_bench: %s\n", m.c_str());
  }
};

struct Stats {
  double median = 0, p10 = 0, p90 = 0, min = 0, max = 0, mean = 0;
  std::size_t n = 0;
};

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < sorted.size() ? sorted[i] * (1 - f) + sorted[i + 1] * f : sorted[i];
}

Stats stats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = quantile(v, 0.5);
  s.p10 = quantile(v, 0.1);
  s.p90 = quantile(v, 0.9);
  s.min = v.front();
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

// The config's per-control noise standard deviations (sqrt of the sampler's
// covariance diagonal) and the control count, from a pipeline built without
// its optimizer or transport.
bool probe_sigma(const std::string& path, const std::vector<std::string>& overrides, std::vector<double>* sigma,
                 std::string* error) {
  mppi::PipelineConfig cfg = mppi::load_pipeline(path, overrides);
  mppi::RegistryOptions ro;
  ro.plugin_paths = cfg.plugin_paths;
  mppi::Registry registry(ro);
  mppi::BuildOptions bo;
  bo.with_transport = false;
  bo.with_optimizer = false;
  auto p = mppi::build_pipeline(cfg, registry, bo, nullptr, error);
  if (!p || !p->sampler || !p->dynamics) return false;
  const std::vector<double> cov = p->sampler->covariance();
  const int n = p->dynamics->nu();
  sigma->assign(n, 0.0);
  for (int j = 0; j < n && static_cast<std::size_t>(j * n + j) < cov.size(); ++j)
    (*sigma)[j] = std::sqrt(cov[static_cast<std::size_t>(j) * n + j]);
  return true;
}

std::string list(const std::vector<double>& v, double scale = 1.0) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.6g}", i ? "," : "", v[i] * scale);
  return s + "]";
}

// --set overrides of the sampler and parameterisation presets. `sigma`: the
// config's noise standard deviations (one per control).
//   gaussian       the config's sigma (diagonal)
//   colored        the same sigma, exponent 1 (pink) on every control: the filter on all of them
//   nln            sigma / 3.2 (the log-normal factor's rms with log_variance 0.1), as bench_samplers.sh
//   mixture        5 % of the rollouts in a second component around the nominal at half the noise
//   direct         the parameterization section with `direct` (the optimizer's own path)
//   smooth         SMPPI, smoothness 1 on every control (the sampler's sigma is then a rate, per second)
//   spline-linear, spline-cubic   `knots` knots
std::vector<std::string> variant_overrides(const std::string& sampler, const std::string& par, int knots,
                                           const std::vector<double>& sigma) {
  std::vector<std::string> o;
  const std::vector<double> ones(sigma.size(), 1.0), zeros(sigma.size(), 0.0);
  if (sampler == "gaussian") {
    o = {"sampler.plugin=gaussian", "sampler.params={sigma: " + list(sigma) + "}"};
  } else if (sampler == "colored") {
    o = {"sampler.plugin=colored", "sampler.params={sigma: " + list(sigma) + ", exponents: " + list(ones) + "}"};
  } else if (sampler == "nln") {
    o = {"sampler.plugin=nln", "sampler.params={sigma: " + list(sigma, 1.0 / 3.2) + "}"};
  } else if (sampler == "mixture") {
    o = {"sampler.plugin=mixture", "sampler.params={sigma: " + list(sigma) +
                                       ", shares: [0.05], modes: [nominal], means: [" + list(zeros) +
                                       "], sigma_scales: [0.5]}"};
  }
  if (par == "direct") {
    o.push_back("parameterization={plugin: direct}");
  } else if (par == "smooth") {
    o.push_back("parameterization={plugin: smooth, params: {smoothness: [1.0]}}");
  } else if (par == "spline-linear" || par == "spline-cubic") {
    o.push_back(fmt::format("parameterization={{plugin: spline, params: {{knots: {}, interpolation: {}}}}}", knots,
                            par == "spline-cubic" ? "cubic" : "linear"));
  }
  return o;
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto p = line.find(':');
      return p == std::string::npos ? line : line.substr(p + 2);
    }
  return "unknown";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"mppi_bench: time the MPPI optimizer alone (no simulator) for a pipeline YAML"};
  std::string config_path, backend, json_path;
  int rollouts = 0, horizon = 0, threads = -1, iterations = 200, warmup = 20;
  std::vector<std::string> sets;
  std::string sampler, parameterization;
  int knots = 8;
  bool stage_events = false;
  app.add_option("config", config_path, "pipeline YAML")->required();
  app.add_option("--backend", backend, "cpu, cuda or auto (overrides controller.backend)")
      ->check(CLI::IsMember({"cpu", "cuda", "auto"}));
  app.add_option("--rollouts", rollouts, "K (overrides controller.rollouts)")->check(CLI::PositiveNumber);
  app.add_option("--horizon", horizon, "T (overrides controller.horizon)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "CPU threads, 0 = all cores (overrides controller.threads)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--iterations", iterations, "timed iterations")->check(CLI::PositiveNumber);
  app.add_option("--warmup", warmup, "untimed iterations first")->check(CLI::NonNegativeNumber);
  app.add_option("--json", json_path, "write the figures as JSON to this file");
  app.add_option("--set", sets, "override a YAML value, e.g. --set controller.lambda=0.5");
  app.add_flag("--cuda-stage-times", stage_events,
               "backend cuda: shortcut for --set controller.cuda_stage_events=true (CUDA events between the "
               "stages inside the graph, so that the stage rows are filled; each event adds about a microsecond "
               "to the full iteration, time it without)");
  app.add_option("--sampler", sampler,
                 "replace the config's sampler by a preset on its sigma: gaussian, colored (exponent 1 on every "
                 "control), nln (sigma / 3.2), mixture (5 % around the nominal at half the noise)")
      ->check(CLI::IsMember({"gaussian", "colored", "nln", "mixture"}));
  app.add_option("--parameterization", parameterization,
                 "what the optimizer samples: none (the config's), direct, smooth (smoothness 1), spline-linear, "
                 "spline-cubic (--knots knots)")
      ->check(CLI::IsMember({"none", "direct", "smooth", "spline-linear", "spline-cubic"}));
  app.add_option("--knots", knots, "knots of the spline presets (2 .. horizon)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);

  std::vector<std::string> overrides;
  if (!sampler.empty() || (!parameterization.empty() && parameterization != "none")) {
    std::vector<double> sigma;
    std::string why;
    // The probe sees the parameterisation preset and --set as the run will.
    std::vector<std::string> probe = variant_overrides("", parameterization, knots, sigma);
    probe.insert(probe.end(), sets.begin(), sets.end());
    try {
      if (!sampler.empty() && !probe_sigma(config_path, probe, &sigma, &why)) {
        std::fprintf(stderr, "mppi_bench: --sampler %s: cannot read the config's sampler sigma: %s\n",
                     sampler.c_str(), why.c_str());
        return 2;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 2;
    }
    overrides = variant_overrides(sampler, parameterization, knots, sigma);
  }
  overrides.insert(overrides.end(), sets.begin(), sets.end());
  if (stage_events) overrides.push_back("controller.cuda_stage_events=true");
  if (!backend.empty()) overrides.push_back("controller.backend=" + backend);
  if (rollouts > 0) overrides.push_back(fmt::format("controller.rollouts={}", rollouts));
  if (horizon > 0) overrides.push_back(fmt::format("controller.horizon={}", horizon));
  if (threads >= 0) overrides.push_back(fmt::format("controller.threads={}", threads));

  StderrLogger logger;
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::load_pipeline(config_path, overrides);
  } catch (const mppi::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", config_path.c_str(), e.what());
    return 2;
  }
  mppi::RegistryOptions ro;
  ro.plugin_paths = cfg.plugin_paths;
  mppi::Registry registry(ro);
  mppi::BuildOptions bo;
  bo.with_transport = false;
  std::string err;
  auto p = mppi::build_pipeline(cfg, registry, bo, &logger, &err);
  if (!p) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 2;
  }
  mppi::Optimizer& opt = *p->optimizer;
  const int nx = opt.nx();

  // Start state and reference from the mission, when there is one.
  std::vector<float> x0(nx, 0.f);
  mppi::Reference ref;
  if (cfg.has_mission) {
    mppi::OdometryData odom;
    odom.position = cfg.mission.start_position;
    odom.orientation = {0, 0, std::sin(0.5 * cfg.mission.start_yaw), std::cos(0.5 * cfg.mission.start_yaw)};
    std::string why;
    if (!p->dynamics->state_from_odometry(odom, x0.data(), &why)) std::fill(x0.begin(), x0.end(), 0.f);
    ref.speed_limit = cfg.mission.max_speed;
  }
  if (p->reference) {  // the reference provider's first reference at the start state
    mppi::ReferenceInput in;
    in.state = x0.data();
    in.pose = p->dynamics->pose(x0.data());
    ref = p->reference->update(in);
  }
  opt.set_reference(ref);
  if (p->map && p->map_grid) {
    mppi::MapUpdateInput in;
    in.state = x0.data();
    const mppi::Pose pose = p->dynamics->pose(x0.data());
    in.position = pose.position;
    in.yaw = pose.yaw();
    in.reference = &ref;
    p->map->update(in, *p->map_grid);
    opt.map_changed();
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  using Clock = std::chrono::steady_clock;
  for (int i = 0; i < warmup && !g_stop.load(); ++i) {
    opt.iterate(x0.data());
    opt.shift();
  }
  std::vector<double> wall, sample, rollout, cost, update, smooth, total;
  for (auto* v : {&wall, &sample, &rollout, &cost, &update, &smooth, &total}) v->reserve(iterations);
  for (int i = 0; i < iterations && !g_stop.load(); ++i) {
    const auto t0 = Clock::now();
    opt.iterate(x0.data());
    const auto t1 = Clock::now();
    opt.shift();
    const mppi::StageTimes& st = opt.last_times();
    wall.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    sample.push_back(st.sample);
    rollout.push_back(st.rollout);
    cost.push_back(st.cost);
    update.push_back(st.update);
    smooth.push_back(st.smooth);
    total.push_back(st.total);
  }
  const bool interrupted = g_stop.load();

  const std::string backend_name = opt.backend() == mppi::Backend::kCuda ? "cuda" : "cpu";
  const int used_threads = cfg.controller.threads > 0 ? cfg.controller.threads
                                                      : static_cast<int>(std::thread::hardware_concurrency());
  std::printf("mppi_bench %s\n", cfg.file.c_str());
  const std::string par_name = p->parameterization ? cfg.parameterization.plugin : std::string("none");
  std::printf("  dynamics %s, %d cost(s), sampler %s, smoother %s, parameterization %s\n",
              cfg.dynamics.plugin.c_str(), static_cast<int>(p->costs.size()), cfg.sampler.plugin.c_str(),
              cfg.smoother.plugin.c_str(), par_name.c_str());
  std::printf("  backend %s, K=%d, T=%d, nx=%d, nu=%d, threads=%d, iterations=%zu (warmup %d)%s\n",
              backend_name.c_str(), opt.rollouts(), opt.horizon(), nx, opt.nu(), used_threads, wall.size(),
              warmup, interrupted ? ", interrupted" : "");
  std::printf("  cpu %s (%u hardware threads), %s build\n", cpu_model().c_str(),
              std::thread::hardware_concurrency(), MPPI_BUILD_TYPE);
  std::printf("  %-10s %9s %9s %9s %9s %9s %9s  [ms]\n", "stage", "median", "p10", "p90", "min", "max", "mean");
  nlohmann::json stages = nlohmann::json::object();
  const std::pair<const char*, std::vector<double>*> rows[] = {
      {"sample", &sample}, {"rollout", &rollout}, {"cost", &cost}, {"update", &update},
      {"smooth", &smooth}, {"total", &total}, {"iteration", &wall}};
  for (const auto& [name, v] : rows) {
    const Stats s = stats(*v);
    std::printf("  %-10s %9.4f %9.4f %9.4f %9.4f %9.4f %9.4f\n", name, s.median, s.p10, s.p90, s.min, s.max,
                s.mean);
    stages[name] = {{"median", s.median}, {"p10", s.p10}, {"p90", s.p90},
                    {"min", s.min},       {"max", s.max}, {"mean", s.mean}};
  }
  const auto& d = opt.diagnostics();
  std::printf("  last iteration: ESS %.2f, min cost %.6g, mean cost %.6g, rejected %d\n",
              d.effective_sample_size, d.min_cost, d.mean_cost, d.rejected);
  if (!json_path.empty()) {
    nlohmann::json j;
    j["config"] = cfg.file;
    j["overrides"] = overrides;
    j["backend"] = backend_name;
    j["rollouts"] = opt.rollouts();
    j["horizon"] = opt.horizon();
    j["nx"] = nx;
    j["nu"] = opt.nu();
    j["threads"] = used_threads;
    j["iterations"] = wall.size();
    j["warmup"] = warmup;
    j["interrupted"] = interrupted;
    j["dynamics"] = cfg.dynamics.plugin;
    j["sampler"] = cfg.sampler.plugin;
    j["parameterization"] = par_name;
    j["machine"] = {{"cpu", cpu_model()},
                    {"hardware_threads", std::thread::hardware_concurrency()},
                    {"compiler", std::string(MPPI_DETAIL_COMPILER)},
                    {"build_type", MPPI_BUILD_TYPE}};
    j["stages_ms"] = stages;
    j["diagnostics"] = {{"effective_sample_size", d.effective_sample_size},
                        {"min_cost", d.min_cost},
                        {"mean_cost", d.mean_cost},
                        {"rejected", d.rejected}};
    std::ofstream out(json_path, std::ios::trunc);
    if (!out) {
      std::fprintf(stderr, "mppi_bench: cannot write '%s'\n", json_path.c_str());
      return 1;
    }
    out << j.dump(2) << "\n";
  }
  return interrupted ? 130 : 0;
}
