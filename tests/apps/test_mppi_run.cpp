// mppi_run as a program, run as a child process: the exit codes and
// summary.json's status, the crash reporter (a test plugin that crashes in
// its hot path), --trials with a crashing trial and with SIGINT, the output
// folder policy (--force), command line values validated like the YAML,
// run.yaml and --replay.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#define MPPI_TEST_ALLOC_COUNTER_DEFINE_OPERATORS
#include "common/alloc_counter.hpp"
#include "common/summary_json.hpp"
#include "mppi/crash_report.hpp"
#include "mppi/executive.hpp"

extern char** environ;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(MPPI_TEST_BINARY_DIR) / "tests" / "apps_out" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

using mppi_test::read_json;

/// The toy pipeline: a 3D double integrator in model_sim; `extra_costs` are
/// more lines of the costs list; a goal at `goal_x`.
std::string pipeline(const fs::path& dir, const std::string& extra_costs = "", double goal_x = 3.0,
                     int threads = 1) {
  std::ostringstream s;
  s << "plugin_paths: [" << MPPI_APPS_TEST_PLUGINS << "]\n"
    << "controller: {rollouts: 64, horizon: 20, dt: 0.05, rate: 20, lambda: 1.0, nu: 1000, tail_init: zero, "
       "threads: "
    << threads << ", seed: 3}\n"
    << "dynamics: {plugin: double_integrator, params: {dims: 3}}\n"
       "sampler: {plugin: gaussian, params: {sigma: [1.0, 1.0, 1.0]}}\n"
       "smoother: {plugin: none}\n"
       "costs:\n"
       "  - {name: goal, plugin: quadratic_goal, params: {q: [4, 4, 4, 0.2, 0.2, 0.2], reference_dims: 3}}\n"
    << extra_costs
    << "transport: {plugin: model_sim, params: {delay: 0.02}}\n"
       "mission: {start: [0, 0, 0], goals: [["
    << goal_x
    << ", 1, 0.5]], goal_tolerance: 0.3, max_speed: 2.0, timeout: 100000}\n"
       "reference: {plugin: goal_sequence, params: {land: false, yaw_mode: fixed}}\n"
       "run: {plots: false}\n";
  const fs::path f = dir / "pipeline.yaml";
  std::ofstream(f) << s.str();
  return f.string();
}

struct Child {
  pid_t pid = -1;
  fs::path log;
};

Child start(const std::vector<std::string>& args, const fs::path& log, const std::string& exe = MPPI_RUN_EXE) {
  std::vector<std::string> all = {exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  Child c;
  c.log = log;
  EXPECT_EQ(posix_spawn(&c.pid, exe.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return c;
}

/// The child's exit code (128 + signal when a signal ended it).
int wait_for(const Child& c) {
  int status = 0;
  if (waitpid(c.pid, &status, 0) != c.pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct Result {
  int code = -1;
  std::string output;
};

Result run(const std::vector<std::string>& args, const fs::path& dir, const std::string& exe = MPPI_RUN_EXE) {
  const Child c = start(args, dir / "mppi_run.out", exe);
  Result r;
  r.code = wait_for(c);
  r.output = slurp(c.log);
  return r;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

const std::string kCrashCost = "  - {name: boom, plugin: test_crash_cost, params: {after: 3}}\n";

}  // namespace

// ---------------------------------------------------------------- exit codes
TEST(MppiRunStatus, EveryStopReasonHasItsStatusAndExitCode) {
  using mppi::RunStatus;
  EXPECT_EQ(mppi::classify_stop("model_sim: last goal reached"), RunStatus::kCompleted);
  EXPECT_EQ(mppi::classify_stop("mission complete"), RunStatus::kCompleted);
  EXPECT_EQ(mppi::classify_stop("duration"), RunStatus::kDuration);
  EXPECT_EQ(mppi::classify_stop("signal"), RunStatus::kStopped);
  EXPECT_EQ(mppi::classify_stop("collision"), RunStatus::kCollision);
  EXPECT_EQ(mppi::classify_stop("mission timeout"), RunStatus::kMissionTimeout);
  EXPECT_EQ(mppi::classify_stop("mission failed: guidance: goal 1 of 1 cannot be reached"), RunStatus::kMissionFailed);
  EXPECT_STREQ(mppi::run_status_name(RunStatus::kMissionFailed), "mission_failed");
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kMissionFailed), 0);
  EXPECT_EQ(mppi::classify_stop("model_sim: the state became non-finite"), RunStatus::kDiverged);
  EXPECT_EQ(mppi::classify_stop("error: the simulated state diverged (NaN)"), RunStatus::kDiverged);
  EXPECT_EQ(mppi::classify_stop("error: lock-step: the simulator's clock stopped (timeout 30.000000 s)"),
            RunStatus::kPartnerLost);
  EXPECT_EQ(mppi::classify_stop("error: lock-step: no command for t=1.000 s within 30 s"), RunStatus::kPartnerLost);
  EXPECT_EQ(mppi::classify_stop("error: 11 consecutive cycles failed"), RunStatus::kError);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kCompleted), 0);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kDuration), 0);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kError), 4);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kDiverged), 5);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kPartnerLost), 6);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kCrashed), 7);
  EXPECT_EQ(mppi::run_exit_code(RunStatus::kStopped), 130);
  EXPECT_FALSE(mppi::run_status_ok(RunStatus::kDiverged));
  EXPECT_FALSE(mppi::run_status_ok(RunStatus::kPartnerLost));
  EXPECT_TRUE(mppi::run_status_ok(RunStatus::kCompleted));
}

// A state that becomes non-finite (a start velocity that overflows within the
// run) ends the run with status "diverged", "ok": false and exit code 5.
TEST(MppiRun, NonFiniteStateIsDivergedWithExitCode5) {
  const fs::path dir = fresh_dir("diverged");
  const Result r = run({pipeline(dir), "-o", (dir / "out").string(), "-q", "--set",
                        "transport.params.initial_state=[0, 0, 0, 1e308, 0, 0]", "--duration", "60"},
                       dir);
  EXPECT_EQ(r.code, 5) << r.output;
  const auto s = read_json(dir / "out" / "summary.json");
  EXPECT_EQ(s.at("status"), "diverged") << s.dump(1);
  EXPECT_FALSE(s.at("ok").get<bool>());
  EXPECT_NE(r.output.find("run failed (diverged)"), std::string::npos) << r.output;
}

TEST(MppiRun, CompletedRunExitsZeroWithStatus) {
  const fs::path dir = fresh_dir("completed");
  const Result r = run({pipeline(dir), "-o", (dir / "out").string(), "--no-plots"}, dir);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(read_json(dir / "out" / "summary.json").at("status"), "completed");
  // The outputs line names only what was written: no figures with plots off.
  EXPECT_NE(r.output.find("outputs: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(".png"), std::string::npos) << r.output;
}

// ---------------------------------------------------------------- crash reporter
// The record the hot path makes before each plugin call: no allocation, and
// the enclosing call's record comes back after a nested one.
TEST(CrashSlot, CallScopeRecordsAndRestoresWithoutAllocating) {
  const std::string outer = "costs.goal", inner = "transport.decorators[0]";
  mppi_test::AllocationScope scope;
  {
    mppi::crash::CallScope a(outer, "Cost::running_cost");
    EXPECT_STREQ(mppi::crash::slot().instance, "costs.goal");
    {
      mppi::crash::CallScope b(inner, "Transport::send_command");
      EXPECT_STREQ(mppi::crash::slot().method, "Transport::send_command");
    }
    EXPECT_STREQ(mppi::crash::slot().method, "Cost::running_cost");
    for (int i = 0; i < 1000; ++i) mppi::crash::CallScope c(outer, "Dynamics::step");
  }
  EXPECT_EQ(scope.stop(), 0);
  EXPECT_EQ(mppi::crash::slot().instance, nullptr);
}

TEST(MppiRunCrash, SegfaultInAPluginNamesItWritesTheSummaryAndExits7) {
  for (int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    const fs::path dir = fresh_dir("crash_" + std::to_string(threads));
    const Result r = run({pipeline(dir, kCrashCost, 3.0, threads), "-o", (dir / "out").string(), "-q"}, dir);
    EXPECT_EQ(r.code, 7) << r.output;
    EXPECT_NE(r.output.find("mppi_run: crashed: SIGSEGV in plugin instance 'costs.boom', method Cost::running_cost"),
              std::string::npos)
        << r.output;
    const auto s = read_json(dir / "out" / "summary.json");
    EXPECT_EQ(s.at("status"), "crashed");
    EXPECT_FALSE(s.at("ok").get<bool>());
    EXPECT_EQ(s.at("crash").at("signal"), "SIGSEGV");
    EXPECT_EQ(s.at("crash").at("instance"), "costs.boom");
    EXPECT_EQ(s.at("crash").at("method"), "Cost::running_cost");
    EXPECT_EQ(s.at("config").at("controller").at("threads").get<int>(), threads);
    // What the run had written is there: timing.csv with its header.
    EXPECT_EQ(slurp(dir / "out" / "timing.csv").rfind("iteration,time,", 0), 0u);
    EXPECT_FALSE(fs::exists(dir / "out" / "summary.json.tmp"));
  }
}

TEST(MppiRunCrash, AbortInAPluginIsReportedToo) {
  const fs::path dir = fresh_dir("crash_abort");
  const Result r = run({pipeline(dir, "  - {name: boom, plugin: test_crash_cost, params: {mode: abort}}\n"), "-o",
                        (dir / "out").string(), "-q"},
                       dir);
  EXPECT_EQ(r.code, 7) << r.output;
  EXPECT_NE(r.output.find("crashed: SIGABRT in plugin instance 'costs.boom', method Cost::running_cost"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(read_json(dir / "out" / "summary.json").at("crash").at("signal"), "SIGABRT");
}

TEST(MppiRunCrash, TrialsReportTheCrashedTrial) {
  const fs::path dir = fresh_dir("crash_trials");
  const Result r = run({pipeline(dir, kCrashCost), "-o", (dir / "out").string(), "--trials", "2", "-j", "1"}, dir);
  EXPECT_EQ(r.code, 1) << r.output;
  const auto t = read_json(dir / "out" / "trials.json");
  EXPECT_EQ(t.at("failed").get<int>(), 2);
  for (const auto& p : t.at("per_trial")) {
    EXPECT_EQ(p.at("exit_code").get<int>(), 7) << p.dump();
    EXPECT_EQ(p.at("status"), "crashed") << p.dump();
  }
  EXPECT_NE(r.output.find("trial 1 (seed 4): crashed"), std::string::npos) << r.output;
  EXPECT_NE(slurp(dir / "out" / "trial_000" / "log.txt").find("SIGSEGV in plugin instance 'costs.boom'"),
            std::string::npos);
}

// ---------------------------------------------------------------- signals and --trials
TEST(MppiRunTrials, SigintIsForwardedAndTrialsNotRunAreStopped) {
  const fs::path dir = fresh_dir("trials_sigint");
  const fs::path out = dir / "out";
  // A goal that is never reached: only the signal ends the first trial.
  const Child c = start({pipeline(dir, "", 1.0e9), "-o", out.string(), "--trials", "3", "-j", "1"},
                        dir / "mppi_run.out");
  // Wait until the first trial is flying (its timing.csv has rows), then signal the parent only.
  const fs::path timing = out / "trial_000" / "timing.csv";
  for (int i = 0; i < 6000 && lines(slurp(timing)) < 3; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(lines(slurp(timing)), 3) << "the first trial never started";
  ASSERT_EQ(kill(c.pid, SIGINT), 0);
  const int code = wait_for(c);
  const std::string output = slurp(c.log);
  EXPECT_EQ(code, 130) << output;
  const auto t = read_json(out / "trials.json");
  const auto& p = t.at("per_trial");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_TRUE(p[0].at("ran").get<bool>());
  EXPECT_EQ(p[0].at("status"), "stopped") << p[0].dump();
  EXPECT_EQ(p[0].at("exit_code").get<int>(), 130);
  EXPECT_EQ(read_json(out / "trial_000" / "summary.json").at("stop_reason"), "signal");
  for (int i : {1, 2}) {
    EXPECT_FALSE(p[i].at("ran").get<bool>()) << p[i].dump();
    EXPECT_EQ(p[i].at("status"), "stopped");
    EXPECT_TRUE(p[i].at("exit_code").is_null());
    EXPECT_FALSE(fs::exists(out / ("trial_00" + std::to_string(i))));
  }
  EXPECT_EQ(t.at("stopped").get<int>(), 3);
  EXPECT_EQ(t.at("failed").get<int>(), 0);
  EXPECT_NE(output.find("trial 2 (seed 5): stopped (not run)"), std::string::npos) << output;
}

// ---------------------------------------------------------------- output folder
TEST(MppiRunOutput, AnEarlierRunIsRefusedAndForceRemovesOnlyItsFiles) {
  const fs::path dir = fresh_dir("force");
  const fs::path out = dir / "out";
  const std::string yaml = pipeline(dir);
  ASSERT_EQ(run({yaml, "-o", out.string(), "--trials", "3", "-j", "1", "-q"}, dir).code, 0);
  ASSERT_TRUE(fs::exists(out / "trial_002" / "summary.json"));
  // Files of an earlier run that this run would not write, and the user's own files.
  fs::create_directories(out / "maps");
  std::ofstream(out / "maps" / "map_0003.grid") << "stale\n";
  std::ofstream(out / "maps" / "notes.txt") << "mine\n";
  std::ofstream(out / "notes.txt") << "mine\n";
  const std::string before = slurp(out / "trials.json");

  const Result refused = run({yaml, "-o", out.string(), "-q"}, dir);
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_EQ(lines(refused.output), 1) << refused.output;
  EXPECT_NE(refused.output.find("holds an earlier run"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("--force"), std::string::npos) << refused.output;
  EXPECT_EQ(slurp(out / "trials.json"), before);  // untouched
  EXPECT_FALSE(fs::exists(out / "timing.csv"));

  const Result forced = run({yaml, "-o", out.string(), "-q", "--force"}, dir);
  EXPECT_EQ(forced.code, 0) << forced.output;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(out / "run.yaml"));
  for (const char* stale : {"trial_000", "trial_002", "trials.json", "trials.md", "maps/map_0003.grid"})
    EXPECT_FALSE(fs::exists(out / stale)) << stale;
  EXPECT_EQ(slurp(out / "notes.txt"), "mine\n");
  EXPECT_EQ(slurp(out / "maps" / "notes.txt"), "mine\n");
}

// ---------------------------------------------------------------- command line values
TEST(MppiRunCli, ValuesAreValidatedLikeTheirYamlKeys) {
  const fs::path dir = fresh_dir("cli");
  const std::string yaml = pipeline(dir);
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  const Case cases[] = {
      {{"--seed", "-1"}, "--seed: controller.seed: value -1 is out of range"},
      {{"--seed", "1.5"}, "--seed: controller.seed"},
      {{"--duration", "-5"}, "--duration: run.duration: value -5 is out of range"},
      {{"--duration", "nan"}, "--duration: run.duration"},
      {{"--duration", "inf"}, "--duration: run.duration"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = {yaml, "-o", (dir / "out").string()};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const Result r = run(args, dir);
    EXPECT_EQ(r.code, 2) << c.args[1] << ": " << r.output;
    EXPECT_EQ(lines(r.output), 1) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
  const Result help = run({"--help"}, dir);
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.output.find("Exit codes"), std::string::npos);
  EXPECT_NE(help.output.find("7    crashed"), std::string::npos) << help.output;
}

// An mppi_run outside its build tree's bin/ (an installed one) does not load
// plugins from the build tree it was built in; MPPI_PLUGIN_PATH still works.
TEST(MppiRunCli, ABinaryOutsideItsBuildTreeDoesNotSearchIt) {
  const fs::path dir = fresh_dir("installed");
  std::string yaml = slurp(pipeline(dir));
  yaml = yaml.substr(yaml.find('\n') + 1);  // no plugin_paths
  std::ofstream(dir / "plain.yaml") << yaml;
  fs::create_directories(dir / "bin");
  const std::string copy = (dir / "bin" / "mppi_run").string();
  fs::copy_file(MPPI_RUN_EXE, copy, fs::copy_options::overwrite_existing);
  const char* env = std::getenv("MPPI_PLUGIN_PATH");
  const std::string saved = env ? env : "";
  unsetenv("MPPI_PLUGIN_PATH");
  const Result in_tree = run({(dir / "plain.yaml").string(), "--check"}, dir);
  const Result outside = run({(dir / "plain.yaml").string(), "--check"}, dir, copy);
  setenv("MPPI_PLUGIN_PATH", (fs::path(MPPI_RUN_EXE).parent_path().parent_path() / "lib" / "mppi" / "plugins").c_str(), 1);
  const Result with_path = run({(dir / "plain.yaml").string(), "--check"}, dir, copy);
  if (env) setenv("MPPI_PLUGIN_PATH", saved.c_str(), 1); else unsetenv("MPPI_PLUGIN_PATH");
  EXPECT_EQ(in_tree.code, 0) << in_tree.output;
  EXPECT_EQ(outside.code, 3) << outside.output;
  EXPECT_NE(outside.output.find("plugin 'double_integrator' not found"), std::string::npos) << outside.output;
  EXPECT_NE(outside.output.find("build tree: (none)"), std::string::npos) << outside.output;
  // The file is named once, at the start of the line.
  const std::string file = (dir / "plain.yaml").string();
  EXPECT_EQ(outside.output.rfind(file + ":2:1: ", 0), 0u) << outside.output;
  EXPECT_EQ(outside.output.find(file, file.size()), std::string::npos) << outside.output;
  EXPECT_EQ(with_path.code, 0) << with_path.output;
}

// ---------------------------------------------------------------- provenance
TEST(MppiRunManifest, RecordsTheEffectiveSeedAndTheLibraries) {
  const fs::path dir = fresh_dir("manifest");
  const fs::path out = dir / "out";
  const Result r = run({pipeline(dir), "-o", out.string(), "-q", "--seed", "5", "--set", "controller.rollouts=96"},
                       dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string m = slurp(out / "run.yaml");
  EXPECT_NE(m.find("\nseed: 5\n"), std::string::npos) << m;
  EXPECT_NE(m.find("rollouts: 96"), std::string::npos) << m;
  EXPECT_NE(m.find("abi: "), std::string::npos);
  EXPECT_NE(m.find("git_revision: "), std::string::npos);
  EXPECT_NE(m.find("cores: "), std::string::npos);
  EXPECT_NE(m.find("command_line: ["), std::string::npos);
  // Every instance with its library and a SHA-256 of it.
  for (const char* inst : {"dynamics", "sampler", "smoother", "costs.goal", "reference", "transport"})
    EXPECT_NE(m.find(std::string("instance: ") + inst + "\n"), std::string::npos) << inst << "\n" << m;
  const std::regex lib("library: (/[^\n]+libmppi_dynamics_toys\\.so)\n    version: [0-9.]+\n    sha256: [0-9a-f]{64}\n");
  std::smatch mt;
  ASSERT_TRUE(std::regex_search(m, mt, lib)) << m;
  EXPECT_TRUE(fs::exists(mt[1].str()));
  // summary.json's configuration holds the effective seed too.
  EXPECT_EQ(read_json(out / "summary.json").at("config").at("controller").at("seed").get<long long>(), 5);
}

// The trajectory of a replay is the original's, bit for bit (every column
// but the measured computation time, iteration_ms).
TEST(MppiRunManifest, ReplayRepeatsTheTrajectoryBitForBit) {
  const fs::path dir = fresh_dir("replay");
  const fs::path out = dir / "out";
  const Result r = run({pipeline(dir, "", 1.0e9, 2), "-o", out.string(), "-q", "--seed", "11", "--duration", "3"}, dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const Result again = run({"--replay", out.string(), "-q"}, dir);
  ASSERT_EQ(again.code, 0) << again.output;
  auto without_time = [](const fs::path& f) {
    std::ifstream in(f);
    std::string line, all;
    int col_ms = -1;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      std::stringstream ss(line);
      std::string c;
      while (std::getline(ss, c, ',')) cells.push_back(c);
      if (col_ms < 0)
        for (std::size_t i = 0; i < cells.size(); ++i)
          if (cells[i] == "iteration_ms") col_ms = static_cast<int>(i);
      for (std::size_t i = 0; i < cells.size(); ++i)
        if (static_cast<int>(i) != col_ms) all += cells[i] + ",";
      all += "\n";
    }
    return all;
  };
  const std::string a = without_time(out / "trajectory.csv");
  const std::string b = without_time(out / "replay" / "trajectory.csv");
  EXPECT_GT(lines(a), 50);  // 3 s at 20 Hz
  EXPECT_EQ(a, b);
  const auto sa = read_json(out / "summary.json"), sb = read_json(out / "replay" / "summary.json");
  EXPECT_EQ(sb.at("config").at("controller").at("seed").get<long long>(), 11);
  EXPECT_EQ(sa.at("distance_m").get<double>(), sb.at("distance_m").get<double>());
  // A folder without a manifest is a one-line error.
  const Result none = run({"--replay", dir.string()}, dir);
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.output.find("no run manifest"), std::string::npos) << none.output;
}
