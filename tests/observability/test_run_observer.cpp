// The executive's RunObserver hook (mppi/run_observer.hpp): every iteration
// reaches each observer once, in order, on one thread that is not the
// control loop, with the values of timing.csv and trajectory.csv; map
// snapshots arrive; on_finish gets the stop reason after the last iteration;
// an observer that throws in on_start is left out with one logged line; a
// slow observer in a simulated-clock run loses nothing.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/run_observer.hpp"

namespace fs = std::filesystem;

namespace {

std::string toy_yaml(double duration, int rollouts_shown) {
  std::ostringstream s;
  s << "controller: {rollouts: 64, horizon: 10, dt: 0.05, rate: 20, lambda: 0.5, nu: 1000, tail_init: zero, "
       "threads: 1, seed: 7, visualize_rollouts: "
    << rollouts_shown
    << "}\n"
       "dynamics: {plugin: double_integrator, params: {dims: 3}}\n"
       "sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}\n"
       "smoother: {plugin: none}\n"
       "costs:\n"
       "  - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}\n"
       "transport: {plugin: model_sim}\n"
       "mission: {start: [0, 0, 0], goals: [[10000, 1, 0.5]], goal_tolerance: 0.3, max_speed: 2.0, timeout: 1000}\n"
       "reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}\n"
       "run: {duration: "
    << duration << ", plots: false}\n";
  return s.str();
}

struct Seen {
  std::uint64_t iteration;
  double time, elapsed, ess, iteration_ms, lambda;
  std::vector<float> x;
  int rollout_count;
  bool nominal_starts_at_x;
  std::thread::id thread;
};

class Recorder : public mppi::RunObserver {
 public:
  explicit Recorder(int delay_us = 0) : delay_us_(delay_us) {}
  void on_start(const mppi::RunInfo& info) override {
    info_ = info;
    started = true;
  }
  void on_iteration(const mppi::RunObservation& o) override {
    Seen s{o.iteration, o.time, o.elapsed, o.ess, o.iteration_ms, o.lambda, {}, o.rollout_count, false,
           std::this_thread::get_id()};
    if (o.x) s.x.assign(o.x, o.x + info_.nx);
    if (o.nominal && o.x) {
      s.nominal_starts_at_x = true;
      for (int i = 0; i < info_.nx; ++i) s.nominal_starts_at_x = s.nominal_starts_at_x && o.nominal[i] == o.x[i];
    }
    seen.push_back(std::move(s));
    if (finished) late = true;
    if (delay_us_ > 0) std::this_thread::sleep_for(std::chrono::microseconds(delay_us_));
  }
  void on_map(const mppi::VoxelGrid&, double elapsed) override { maps.push_back(elapsed); }
  void on_finish(const std::string& reason) override {
    finished = true;
    stop_reason = reason;
  }
  mppi::RunInfo info_;
  bool started = false, finished = false, late = false;
  std::string stop_reason;
  std::vector<Seen> seen;
  std::vector<double> maps;

 private:
  int delay_us_;
};

class Throws : public mppi::RunObserver {
 public:
  void on_start(const mppi::RunInfo&) override { throw std::runtime_error("cannot open the thing"); }
  void on_iteration(const mppi::RunObservation&) override { ++calls; }
  void on_finish(const std::string&) override { ++calls; }
  int calls = 0;
};

struct Capture : mppi::Logger {
  void log(Level, const std::string& m) override {
    std::lock_guard<std::mutex> lk(mu);
    lines.push_back(m);
  }
  std::mutex mu;
  std::vector<std::string> lines;
};

std::vector<std::vector<double>> read_csv(const fs::path& f) {
  std::vector<std::vector<double>> rows;
  std::ifstream in(f);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream s(line);
    std::string x;
    while (std::getline(s, x, ',')) r.push_back(std::stod(x));
    rows.push_back(r);
  }
  return rows;
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "observability_out" / ("observer_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

mppi::RunResult run(const fs::path& dir, const std::string& yaml, std::vector<std::shared_ptr<mppi::RunObserver>> obs,
                    mppi::Logger* log) {
  const fs::path f = dir / "pipeline.yaml";
  std::ofstream(f) << yaml;
  const mppi::PipelineConfig cfg = mppi::load_pipeline(f.string());
  mppi::ExecutiveOptions eo;
  eo.output_dir = (dir / "out").string();
  eo.quiet = true;
  eo.handle_signals = false;
  eo.observers = std::move(obs);
  eo.logger = log;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  EXPECT_TRUE(exec) << error;
  if (!exec) return {};
  return exec->run();
}

double metric(const mppi::RunResult& r, const std::string& k) {
  for (const auto& m : r.metrics)
    if (m.key == k) return m.value;
  return -1;
}

}  // namespace

TEST(RunObserver, EveryIterationInOrderOffTheLoopWithTheRunsValues) {
  const fs::path dir = fresh_dir("values");
  auto rec = std::make_shared<Recorder>();
  auto bad = std::make_shared<Throws>();
  Capture log;
  const mppi::RunResult r = run(dir, toy_yaml(3.0, 3), {bad, rec}, &log);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(rec->started);
  EXPECT_TRUE(rec->finished);
  EXPECT_FALSE(rec->late) << "an iteration after on_finish";
  EXPECT_EQ(rec->stop_reason, "duration");
  EXPECT_EQ(rec->info_.nx, 6);
  EXPECT_EQ(rec->info_.nu, 3);
  EXPECT_EQ(rec->info_.horizon, 10);
  EXPECT_EQ(rec->info_.rollouts, 3);
  EXPECT_EQ(rec->info_.clock, mppi::ClockMode::kSimulated);
  EXPECT_EQ(bad->calls, 0);
  int refusals = 0;
  for (const auto& l : log.lines) refusals += l == "run observer left out: cannot open the thing";
  EXPECT_EQ(refusals, 1);
  const auto timing = read_csv(dir / "out" / "timing.csv");
  const auto traj = read_csv(dir / "out" / "trajectory.csv");
  ASSERT_EQ(rec->seen.size(), timing.size());
  ASSERT_EQ(rec->seen.size(), r.iterations);
  ASSERT_EQ(traj.size(), timing.size());
  const std::thread::id writer = rec->seen.front().thread;
  EXPECT_NE(writer, std::this_thread::get_id()) << "observers run on the writer thread, not the loop";
  for (std::size_t i = 0; i < rec->seen.size(); ++i) {
    const Seen& s = rec->seen[i];
    EXPECT_EQ(s.iteration, i + 1);  // timing.csv counts from 1
    EXPECT_EQ(s.thread, writer);
    EXPECT_NEAR(s.elapsed, timing[i][1], 1e-4);
    EXPECT_NEAR(s.time, traj[i][0], 1e-6);
    EXPECT_NEAR(s.ess, timing[i][9], 1e-3 + 1e-3 * timing[i][9]);
    EXPECT_NEAR(s.iteration_ms, timing[i][7], 1e-4);
    EXPECT_EQ(s.lambda, 0.5);
    ASSERT_EQ(s.x.size(), 6u);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(s.x[k], traj[i][1 + k], 1e-6) << i << " " << k;  // model_sim: x = true state
    EXPECT_EQ(s.rollout_count, 3);
    EXPECT_TRUE(s.nominal_starts_at_x) << i;
  }
  EXPECT_EQ(metric(r, "observer_records_dropped"), 0);
}

TEST(RunObserver, ASlowObserverOfASimulatedRunLosesNothing) {
  const fs::path dir = fresh_dir("slow");
  // 1 ms per iteration, far slower than the toy loop, for 3000 iterations:
  // more than the ring's slots (at most 2048), so the loop must wait for it.
  auto rec = std::make_shared<Recorder>(1000);
  Capture log;
  const mppi::RunResult r = run(dir, toy_yaml(150.0, 0), {rec}, &log);
  EXPECT_GT(r.iterations, 2048u);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(rec->seen.size(), r.iterations);
  EXPECT_EQ(metric(r, "observer_records_dropped"), 0);
  for (std::size_t i = 0; i < rec->seen.size(); ++i) ASSERT_EQ(rec->seen[i].iteration, i + 1);
}

TEST(RunObserver, NoObserverLeavesTheRunAsItWas) {
  const fs::path dir = fresh_dir("none");
  Capture log;
  const mppi::RunResult r = run(dir, toy_yaml(1.0, 0), {}, &log);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(metric(r, "observer_records_dropped"), -1) << "the metric only exists with observers";
}
