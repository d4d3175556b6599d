// Executive: a double-integrator pipeline reaches its goal, stage timings are
// recorded, and SIGINT leaves complete outputs.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"
#include "mppi/interruptible_sleep.hpp"
#include "common/run_metrics.hpp"
#include "loop_records.hpp"
#include "executive/reference_stage.hpp"
#include "map_watch.hpp"

namespace fs = std::filesystem;

namespace {

std::string toy_yaml(double goal_x, double duration, double timeout = 60.0) {
  std::ostringstream s;
  s << "controller: {rollouts: 256, horizon: 30, dt: 0.05, rate: 20, lambda: 1.0, nu: 1000, "
       "tail_init: zero, threads: 2, seed: 7}\n"
       "dynamics: {plugin: double_integrator, params: {dims: 3}}\n"
       "sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}\n"
       "smoother: {plugin: none}\n"
       "costs:\n"
       "  - {name: goal, plugin: quadratic_goal, weight: 1.0, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}\n"
       "transport: {plugin: model_sim}\n"
       "mission: {start: [0, 0, 0], goals: [["
    << goal_x << ", 1, 0.5]], goal_tolerance: 0.3, max_speed: 2.0, timeout: "
    << timeout << "}\n"
       "reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}\n"
       "run: {duration: "
    << duration << ", plots: false}\n";
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "executive_out" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string write_yaml(const fs::path& dir, const std::string& text) {
  const fs::path f = dir / "pipeline.yaml";
  std::ofstream(f) << text;
  return f.string();
}

int count_lines(const fs::path& f, bool* ends_with_newline) {
  std::ifstream in(f, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  *ends_with_newline = !all.empty() && all.back() == '\n';
  int n = 0;
  for (char c : all) n += c == '\n';
  return n;
}

using mppi_test::metric;

/// A quiet run into <dir>/out, without signal handlers.
mppi::ExecutiveOptions test_options(const fs::path& dir) {
  mppi::ExecutiveOptions eo;
  eo.output_dir = (dir / "out").string();
  eo.quiet = true;
  eo.handle_signals = false;
  return eo;
}

}  // namespace

TEST(Executive, DoubleIntegratorReachesGoalAndRecordsTimings) {
  const fs::path dir = fresh_dir("reach");
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(3.0, 0.0)));
  mppi::ExecutiveOptions eo = test_options(dir);
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.stop_reason.find("reached"), std::string::npos) << r.stop_reason;
  EXPECT_GT(r.iterations, 5u);
  EXPECT_LT(r.iterations, 60u * 20u);  // reached well before the mission timeout
  EXPECT_GT(metric(r, "mppi_ms_mean"), 0.0);

  // timing.csv: a header plus one complete row per cycle with non-negative stage times
  bool nl = false;
  const fs::path timing = dir / "out" / "timing.csv";
  ASSERT_TRUE(fs::exists(timing));
  const int lines = count_lines(timing, &nl);
  EXPECT_TRUE(nl);
  EXPECT_EQ(lines, static_cast<int>(r.iterations) + 1);
  std::ifstream in(timing);
  std::string header, row;
  std::getline(in, header);
  EXPECT_NE(header.find("rollout_ms"), std::string::npos);
  std::getline(in, row);
  double sum = 0;
  std::stringstream ss(row);
  std::string cell;
  int col = 0;
  double lambda = 0;
  while (std::getline(ss, cell, ',')) {
    if (col >= 2 && col <= 7) {
      const double v = std::stod(cell);
      EXPECT_GE(v, 0.0) << "column " << col;
      sum += v;
    }
    if (col == 15) lambda = std::stod(cell);
    ++col;
  }
  EXPECT_EQ(col, 16);
  EXPECT_NE(header.find(",lambda"), std::string::npos) << header;
  EXPECT_GT(lambda, 0.0);  // the temperature of the row's weights
  EXPECT_GT(sum, 0.0);

  std::ifstream sj(dir / "out" / "summary.json");
  const auto j = nlohmann::json::parse(sj);
  EXPECT_TRUE(j.at("ok").get<bool>());
  EXPECT_GT(j.at("mppi_ms_mean").get<double>(), 0.0);
  EXPECT_TRUE(j.at("config").is_object());
}

TEST(Executive, SigintLeavesCompleteOutputs) {
  const fs::path dir = fresh_dir("sigint");
  // A goal that cannot be reached in any reasonable time and a long duration:
  // only the signal stops the run.
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(1.0e9, 100000.0, 100000.0)));
  mppi::ExecutiveOptions eo;
  eo.output_dir = (dir / "out").string();
  eo.quiet = true;
  eo.handle_signals = true;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  // Signal only once run() is under way (its handler is installed before timing.csv is
  // created): on a loaded machine create() and start-up can take longer than any fixed delay.
  const fs::path timing = dir / "out" / "timing.csv";
  std::thread killer([timing] {
    for (int i = 0; i < 6000 && !fs::exists(timing); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    kill(getpid(), SIGINT);
  });
  const mppi::RunResult r = exec->run();
  killer.join();
  EXPECT_EQ(r.stop_reason, "signal");
  EXPECT_GT(r.iterations, 0u);
  bool nl = false;
  EXPECT_EQ(count_lines(dir / "out" / "timing.csv", &nl), static_cast<int>(r.iterations) + 1);
  EXPECT_TRUE(nl);
  std::ifstream sj(dir / "out" / "summary.json");
  ASSERT_TRUE(sj.good());
  const auto j = nlohmann::json::parse(sj);  // throws (fails) on a truncated file
  EXPECT_EQ(j.at("stop_reason").get<std::string>(), "signal");
  EXPECT_EQ(j.at("iterations").get<double>(), static_cast<double>(r.iterations));
}

TEST(Executive, FaultInjectionSoakRecovers) {
  const fs::path dir = fresh_dir("faults");
  // Goal far away so the run lasts the whole duration; faults every ~0.5 s of every kind.
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(1000.0, 120.0, 100000.0)));
  mppi::ExecutiveOptions eo = test_options(dir);
  eo.faults = "period=0.5,seed=3,length=0.8";
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "duration");
  EXPECT_GT(metric(r, "faults_total"), 50.0);
  EXPECT_GT(metric(r, "faults_nan"), 0.0);
  EXPECT_GT(metric(r, "rejected_states"), 0.0);        // NaN samples dropped
  EXPECT_GT(metric(r, "out_of_order_states"), 0.0);    // reordered and late samples dropped
  EXPECT_GT(metric(r, "duplicate_states"), 0.0);
  EXPECT_GT(metric(r, "plugin_errors"), 0.0);          // injected exceptions survived
  EXPECT_GT(metric(r, "failsafe_engagements"), 0.0);   // dropouts engage the failsafe...
  EXPECT_LT(metric(r, "failsafe_cycles"), 0.5 * static_cast<double>(r.iterations + metric(r, "failsafe_cycles")));
  EXPECT_GT(r.iterations, 1000u);                      // ...and it releases: most cycles are nominal
  bool nl = false;
  const int rows = count_lines(dir / "out" / "timing.csv", &nl);
  EXPECT_TRUE(nl);
  EXPECT_GE(rows, static_cast<int>(r.iterations) + 1);  // failsafe cycles have rows too
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
}

TEST(Executive, BadFaultSpecIsAOneLineError) {
  const fs::path dir = fresh_dir("badfaults");
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(1.0, 1.0)));
  mppi::ExecutiveOptions eo;
  eo.faults = "period=1,kinds=dropout+meteor";
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  EXPECT_FALSE(exec);
  EXPECT_NE(error.find("unknown fault kind 'meteor'"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

// ---- events off the loop, map-change notification ---------------------------------------

namespace {

class LinesLogger : public mppi::Logger {
 public:
  void log(Level, const std::string& m) override {
    std::lock_guard<std::mutex> lk(mu_);
    lines_.push_back(m);
  }
  std::vector<std::string> lines() {
    std::lock_guard<std::mutex> lk(mu_);
    return lines_;
  }

 private:
  std::mutex mu_;
  std::vector<std::string> lines_;
};

}  // namespace

// Dropouts engage the failsafe and it releases: the log has the same lines as
// before (now written by the writer thread), engaged and released alternating,
// one engaged line per engagement, and the injected plugin errors' lines.
TEST(Executive, LoopEventsAreLoggedInOrderByTheWriter) {
  const fs::path dir = fresh_dir("events");
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(1000.0, 20.0, 100000.0)));
  LinesLogger logger;
  mppi::ExecutiveOptions eo;
  eo.quiet = true;
  eo.handle_signals = false;
  eo.logger = &logger;
  eo.faults = "period=0.5,seed=5,length=0.8,kinds=dropout+throw";
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  const std::regex engaged(R"(^t=\d+\.\d\ds: no fresh state for \d+\.\d\ds: failsafe 'nominal' engaged$)");
  const std::regex released(R"(^t=\d+\.\d\ds: state back: failsafe released$)");
  const std::regex failed(
      R"(^t=\d+\.\d\ds: cycle failed \(injected fault: a plugin threw in the middle of the run\): failsafe for this cycle$)");
  int n_engaged = 0, n_released = 0, n_failed = 0;
  bool in_failsafe = false;
  double last_t = -1;
  for (const auto& line : logger.lines()) {
    const bool e = std::regex_match(line, engaged), rel = std::regex_match(line, released);
    if (std::regex_match(line, failed)) ++n_failed;
    if (!e && !rel) continue;
    EXPECT_NE(e, in_failsafe) << "out of order: " << line;
    in_failsafe = e;
    (e ? n_engaged : n_released) += 1;
    const double t = std::stod(line.substr(2));
    EXPECT_GE(t, last_t) << line;
    last_t = t;
  }
  EXPECT_GT(n_engaged, 3);
  EXPECT_EQ(n_engaged, static_cast<int>(metric(r, "failsafe_engagements")));
  EXPECT_GE(n_released, n_engaged - 1);
  EXPECT_GT(n_failed, 0);
  EXPECT_LE(n_failed, static_cast<int>(metric(r, "plugin_errors")));
  EXPECT_EQ(metric(r, "timing_rows_dropped"), 0.0);
}

// The writer side reassembles an event's text from its records (long texts
// span several), cuts beyond the limit, and keeps the order with timing rows.
TEST(LoopRecords, EventTextSurvivesTheRingInOrder) {
  mppi::TimingRing ring(64);
  std::string long_text;
  for (int i = 0; i < 200; ++i) long_text += static_cast<char>('a' + i % 26);
  mppi::LoopRecord row;
  row.kind = mppi::LoopRecord::kRow;
  row.row.iteration = 7;
  mppi::push_event(ring, mppi::EventCode::kFailsafeReleased, 1.5);
  ASSERT_TRUE(ring.push(row));
  mppi::push_event(ring, mppi::EventCode::kCycleFailed, 2.5, 0, 0, 0, long_text.c_str());
  const std::string huge(2000, 'x');
  mppi::push_event(ring, mppi::EventCode::kCycleFailed, 3.5, 0, 0, 0, huge.c_str());
  mppi::push_event(ring, mppi::EventCode::kGoalAccepted, 1, 2, 3);
  std::vector<std::string> seen;
  mppi::EventAssembler as;
  auto on_event = [&](const mppi::EventRecord& e, const std::string& text) {
    seen.push_back(std::to_string(static_cast<int>(e.code)) + ":" + std::to_string(e.v[0]) + ":" + text);
  };
  auto on_row = [&](const mppi::TimingRow& t) { seen.push_back("row " + std::to_string(t.iteration)); };
  ring.drain([&](const mppi::LoopRecord& r) { as.feed(r, on_event, on_row); });
  as.flush(on_event);
  ASSERT_EQ(seen.size(), 5u);
  EXPECT_EQ(seen[0], "1:1.500000:");
  EXPECT_EQ(seen[1], "row 7");
  EXPECT_EQ(seen[2], "2:2.500000:" + long_text);
  EXPECT_EQ(seen[3], "2:3.500000:" + std::string(mppi::kEventText * mppi::kEventMaxChunks, 'x') + "...");
  EXPECT_EQ(seen[4], "4:1.000000:");
  // A full ring drops the continuation: the event still comes out, marked cut.
  mppi::TimingRing small(2);
  mppi::push_event(small, mppi::EventCode::kCycleFailed, 4.0, 0, 0, 0, long_text.c_str());
  EXPECT_EQ(small.dropped(), 1u);
  seen.clear();
  small.drain([&](const mppi::LoopRecord& r) { as.feed(r, on_event, on_row); });
  as.flush(on_event);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], "2:4.000000:" + long_text.substr(0, 2 * mppi::kEventText) + "...");
}

namespace {

// An optimizer that only counts map_changed().
class CountingOptimizer : public mppi::Optimizer {
 public:
  mppi::Backend backend() const override { return mppi::Backend::kCpu; }
  int rollouts() const override { return 1; }
  int horizon() const override { return 1; }
  int nx() const override { return 1; }
  int nu() const override { return 1; }
  void reset(const float*) override {}
  void set_reference(const mppi::Reference&) override {}
  void map_changed() override { ++changes; }
  const float* iterate(const float*) override { return &u_; }
  void shift() override {}
  const float* nominal_controls() const override { return &u_; }
  const float* nominal_states() override { return &u_; }
  const std::vector<double>& weights() override { return w_; }
  const std::vector<double>& costs() override { return w_; }
  const mppi::OptimizerDiagnostics& diagnostics() const override { return d_; }
  const mppi::StageTimes& last_times() const override { return t_; }
  int changes = 0;

 private:
  float u_ = 0.f;
  std::vector<double> w_{1.0};
  mppi::OptimizerDiagnostics d_;
  mppi::StageTimes t_;
};

}  // namespace

// Whoever writes the grid (a map source, a transport, a test), the optimizer
// is told once before its next iteration, and not when nothing changed.
TEST(MapWatch, NotifiesTheOptimizerOfEveryChangeWhoeverMadeIt) {
  mppi::GridGeometry g;
  g.size = {4, 4, 2};
  g.resolution = {1.0, 1.0, 1.0};
  g.origin = {0.0, 0.0, 0.0};
  mppi::VoxelGrid grid(g, mppi::Cell::kFree);
  CountingOptimizer opt;
  mppi::MapWatch watch(&grid);
  EXPECT_FALSE(watch.sync(opt));
  EXPECT_EQ(opt.changes, 0);
  grid.set(1, 1, 0, mppi::Cell::kOccupied);
  grid.set(2, 1, 0, mppi::Cell::kOccupied);
  EXPECT_TRUE(watch.sync(opt));   // two writes, one notification
  EXPECT_EQ(opt.changes, 1);
  EXPECT_FALSE(watch.sync(opt));  // nothing new
  grid.set(2, 1, 0, mppi::Cell::kOccupied);  // same value: no change
  EXPECT_FALSE(watch.sync(opt));
  grid.mutable_data()[0] = static_cast<std::int8_t>(mppi::Cell::kOccupied);  // raw write marks all dirty
  EXPECT_TRUE(watch.sync(opt));
  EXPECT_EQ(opt.changes, 2);
  EXPECT_EQ(watch.notifications(), 2u);
  EXPECT_EQ(watch.seen_version(), grid.version());
  mppi::MapWatch none(nullptr);
  EXPECT_FALSE(none.sync(opt));
}

// mission.timeout ends the run whatever the transport (model_sim has no timeout of its own).
TEST(Executive, MissionTimeoutEndsAModelSimRun) {
  const fs::path dir = fresh_dir("mission_timeout");
  // goal 1000 m away, no run duration, a 2 s mission timeout at 20 Hz
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(1000.0, 0.0, 2.0)));
  mppi::ExecutiveOptions eo = test_options(dir);
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  const mppi::RunResult r = exec->run();
  EXPECT_EQ(r.stop_reason, "mission timeout");
  EXPECT_GE(r.iterations, 39u);
  EXPECT_LE(r.iterations, 41u);
}

// A pipeline built only to be checked (mppi_run --check) writes nothing: a
// previous run's files in the output folder stay as they are.
TEST(Executive, BuildingWithoutOutputsLeavesAnEarlierRunAlone) {
  const fs::path dir = fresh_dir("check_only");
  const auto cfg = mppi::load_pipeline(write_yaml(dir, toy_yaml(3.0, 0.5)));
  const fs::path out = dir / "out";
  fs::create_directories(out);
  { std::ofstream(out / "trajectory.csv") << "t,x\n0,1\n1,2\n"; }
  mppi::ExecutiveOptions eo;
  eo.output_dir = out.string();
  eo.quiet = true;
  eo.handle_signals = false;
  eo.write_outputs = false;
  std::string error;
  auto exec = mppi::Executive::create(cfg, eo, &error);
  ASSERT_TRUE(exec) << error;
  exec.reset();
  bool nl = false;
  EXPECT_EQ(count_lines(out / "trajectory.csv", &nl), 3) << "the earlier trajectory was truncated";
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

// controller.failsafe must be a mode of the dynamics (or nominal, stop); a
// transport decorator must be one: both one-line errors when the pipeline is built.
TEST(Executive, UnknownFailsafeModeAndNonDecoratorAreOneLineErrors) {
  const fs::path dir = fresh_dir("bad_modes");
  const std::string yaml = write_yaml(dir, toy_yaml(3.0, 0.5));
  std::string error;
  auto cfg = mppi::load_pipeline(yaml, {"controller.failsafe=hover"});
  EXPECT_FALSE(mppi::Executive::create(cfg, test_options(dir), &error));
  EXPECT_NE(error.find("controller.failsafe: 'hover' is not a failsafe mode of dynamics plugin "
                       "'double_integrator' (modes: nominal, stop)"),
            std::string::npos)
      << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
  cfg = mppi::load_pipeline(yaml, {"transport.decorators=[{plugin: model_sim}]"});
  EXPECT_FALSE(mppi::Executive::create(cfg, test_options(dir), &error));
  EXPECT_NE(error.find("plugin 'model_sim' is a transport but not a decorator"), std::string::npos) << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

// model_sim's integration step has a range too (1e-300 spun forever per cycle).
TEST(Executive, ModelSimStepOutOfRangeIsAOneLineError) {
  const fs::path dir = fresh_dir("bad_step");
  const std::string yaml = write_yaml(dir, toy_yaml(3.0, 0.5));
  std::string error;
  auto cfg = mppi::load_pipeline(yaml, {"transport.params.step=1.0e-300"});
  EXPECT_FALSE(mppi::Executive::create(cfg, test_options(dir), &error));
  EXPECT_NE(error.find("step 1e-300 s must be 0 (the controller's dt) or in [1e-05, 10] s"), std::string::npos)
      << error;
  EXPECT_EQ(error.find('\n'), std::string::npos);
}

// The loops wait for their next tick in slices: a stop (a signal) ends the
// wait of a long control period (rate 0.01 Hz: 100 s) at once.
TEST(InterruptibleSleep, AStopEndsTheWait) {
  std::atomic<bool> stop{true};
  const auto far = std::chrono::steady_clock::now() + std::chrono::hours(1);
  EXPECT_FALSE(mppi::sleep_until_or_stop(far, stop));
  stop.store(false);
  std::thread stopper([&stop] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    stop.store(true);
  });
  EXPECT_FALSE(mppi::sleep_until_or_stop(far, stop));
  stopper.join();
  stop.store(false);
  EXPECT_TRUE(mppi::sleep_until_or_stop(std::chrono::steady_clock::now(), stop));
}

namespace {

// A planar state (x, y, theta) and one control, for the reference stage.
class PlanarModel : public mppi::Dynamics {
 public:
  PlanarModel() {
    x_.elements = {{"x", "m", "world"}, {"y", "m", "world"}, {"theta", "rad", "world"}};
    u_.elements = {{"v", "m/s", "body"}};
  }
  const mppi::VectorSpec& state_spec() const override { return x_; }
  const mppi::VectorSpec& control_spec() const override { return u_; }
  void step(const mppi::BatchView<const float>&, const mppi::BatchView<const float>&, float,
            const mppi::BatchView<float>&) const override {}

 private:
  mppi::VectorSpec x_, u_;
};

// A provider whose reference says 1.2 m/s.
class FixedProvider : public mppi::ReferenceProvider {
 public:
  FixedProvider() { ref_.speed_limit = 1.2; }
  const mppi::Reference& update(const mppi::ReferenceInput&) override { return ref_; }
  const mppi::Reference& current() const override { return ref_; }

 private:
  mppi::Reference ref_;
};

// A transport that only reports a speed limit from outside.
class LimitTransport : public mppi::Transport {
 public:
  mppi::ClockMode clock_mode() const override { return mppi::ClockMode::kWall; }
  double now() const override { return 0.0; }
  mppi::StateSample latest_state() override { return {}; }
  void send_command(const mppi::CommandOut&) override {}
  double speed_limit() const override { return limit; }
  double limit = 0.0;
};

}  // namespace

// The transport's speed limit (e.g. Nav2's speed_limit) lowers the cycle's
// Reference::speed_limit below the provider's, and only lowers it; 0 is none.
TEST(ReferenceStage, TransportSpeedLimitLowersTheReference) {
  PlanarModel dyn;
  FixedProvider provider;
  mppi::TimingRing ring(16);
  mppi::ReferenceStage stage(&provider, dyn, nullptr, ring);
  LimitTransport tr;
  mppi::OdometryData odom;
  const float x[3] = {0.f, 0.f, 0.f};
  EXPECT_EQ(stage.update(tr, 0.0, x, odom).speed_limit, 1.2);
  tr.limit = 0.3;
  EXPECT_EQ(stage.update(tr, 0.1, x, odom).speed_limit, 0.3);
  EXPECT_EQ(stage.current().speed_limit, 0.3);
  EXPECT_EQ(provider.current().speed_limit, 1.2) << "the provider's own reference is left alone";
  tr.limit = 2.0;  // above the provider's: the provider's stays
  EXPECT_EQ(stage.update(tr, 0.2, x, odom).speed_limit, 1.2);
  tr.limit = 0.0;
  EXPECT_EQ(stage.update(tr, 0.3, x, odom).speed_limit, 1.2);
  // Without a provider the static reference is lowered alike.
  mppi::ReferenceStage bare(nullptr, dyn, nullptr, ring);
  tr.limit = 0.25;
  EXPECT_EQ(bare.update(tr, 0.0, x, odom).speed_limit, 0.25);
  tr.limit = 0.0;
  EXPECT_EQ(bare.update(tr, 0.1, x, odom).speed_limit, mppi::Reference{}.speed_limit);
}

// A decorator passes the inner transport's limit on.
TEST(ReferenceStage, DecoratorForwardsTheSpeedLimit) {
  auto inner = std::make_shared<LimitTransport>();
  inner->limit = 0.4;
  struct Pass : mppi::TransportDecorator {};
  Pass d;
  d.set_inner(inner);
  EXPECT_EQ(d.speed_limit(), 0.4);
}
