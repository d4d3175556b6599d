#include "trials.hpp"

#include <signal.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/executive.hpp"

extern char** environ;
namespace fs = std::filesystem;

namespace mppi_run {
namespace {

// SIGINT/SIGTERM to the parent: counted here, forwarded to every running
// trial by the loop; no trial is started after the first.
std::atomic<int> g_signals{0};
std::atomic<int> g_last_signal{SIGINT};
extern "C" void on_stop_signal(int sig) {
  g_last_signal.store(sig);
  g_signals.fetch_add(1);
}

struct Child {
  pid_t pid = -1;
  int index = 0;
};

pid_t spawn(const TrialOptions& o, int i, const std::string& dir) {
  std::vector<std::string> args = {o.self};
  args.insert(args.end(), o.base_args.begin(), o.base_args.end());
  args.push_back("--seed");
  args.push_back(std::to_string(o.seed + i));
  args.push_back("--output");
  args.push_back(dir);
  args.push_back("--quiet");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = (fs::path(dir) / "log.txt").string();
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, o.self.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

/// A trial's status from its exit code alone (its summary.json, when there is
/// one, says more).
const char* status_of_exit(int code) {
  switch (code) {
    case mppi::exit_code::kOk: return "completed";
    case mppi::exit_code::kError: return "error";
    case mppi::exit_code::kDiverged: return "diverged";
    case mppi::exit_code::kPartnerLost: return "partner_lost";
    case mppi::exit_code::kCrashed: return "crashed";
    case mppi::exit_code::kStopped: return "stopped";  // also 128 + SIGINT: stopped before its handler was set
    case 128 + SIGTERM: return "stopped";
    default: return code > 128 ? "crashed" : "error";
  }
}

void progress(int done, int total, int failed) {
  const int width = 30;
  const int fill = total > 0 ? done * width / total : width;
  std::fprintf(stderr, "\r[%s%s] %d/%d trials%s", std::string(fill, '#').c_str(),
               std::string(width - fill, '.').c_str(), done, total,
               failed ? fmt::format(" ({} failed)", failed).c_str() : "");
  std::fflush(stderr);
}

}  // namespace

int run_trials(const TrialOptions& o) {
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (ec) {
    std::fprintf(stderr, "mppi_run: cannot create output folder '%s': %s\n", o.output.c_str(), ec.message().c_str());
    return 2;
  }
  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_signals.store(0);
  std::vector<Child> running;
  int next = 0, done = 0, failed = 0, forwarded = 0;
  std::vector<int> exit_codes(o.trials, -1);
  std::vector<bool> started(o.trials, false);
  progress(0, o.trials, 0);
  while (done < o.trials) {
    while (g_signals.load() == 0 && next < o.trials && static_cast<int>(running.size()) < o.jobs) {
      const std::string dir = (fs::path(o.output) / fmt::format("trial_{:03d}", next)).string();
      fs::create_directories(dir, ec);
      const pid_t pid = spawn(o, next, dir);
      started[next] = true;
      if (pid < 0) {
        ++failed;
        ++done;
      } else {
        running.push_back({pid, next});
      }
      ++next;
    }
    if (running.empty()) break;
    // Each signal the parent got goes to every running trial (it then ends
    // its run and writes its outputs, status "stopped").
    const int signals = g_signals.load();
    if (signals > forwarded) {
      for (const Child& c : running) kill(c.pid, g_last_signal.load());
      forwarded = signals;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid == 0 || (pid < 0 && errno == EINTR)) {
      usleep(20 * 1000);  // poll: a signal is forwarded within 20 ms
      continue;
    }
    if (pid < 0) break;
    for (std::size_t k = 0; k < running.size(); ++k) {
      if (running[k].pid != pid) continue;
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      exit_codes[running[k].index] = code;
      if (code != 0 && code != mppi::exit_code::kStopped && code != 128 + SIGTERM) ++failed;
      ++done;
      running.erase(running.begin() + static_cast<long>(k));
      break;
    }
    progress(done, o.trials, failed);
  }
  std::fprintf(stderr, "\n");
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  const bool interrupted = g_signals.load() > 0;

  // ---- aggregate
  const std::vector<std::string> keys = {"n_collisions", "completion_percent", "time_s",      "distance_m",
                                         "mean_speed_mps", "energy_wh",        "mppi_ms_mean", "mppi_ms_std"};
  std::map<std::string, std::vector<double>> values;
  int stopped = 0;
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (int i = 0; i < o.trials; ++i) {
    const fs::path f = fs::path(o.output) / fmt::format("trial_{:03d}", i) / "summary.json";
    nlohmann::ordered_json t;
    t["trial"] = i;
    t["seed"] = o.seed + i;
    if (!started[i]) {
      // Never ran: the parent was stopped first.
      t["status"] = "stopped";
      t["ran"] = false;
      t["exit_code"] = nullptr;
      ++stopped;
      all.push_back(t);
      continue;
    }
    const int code = exit_codes[i];
    t["ran"] = true;
    t["exit_code"] = code;
    t["status"] = status_of_exit(code);
    if (code > 128 && code != mppi::exit_code::kStopped && code != 128 + SIGTERM) t["signal"] = strsignal(code - 128);
    if (code == mppi::exit_code::kStopped || code == 128 + SIGTERM) ++stopped;
    std::ifstream in(f);
    if (in) {
      try {
        nlohmann::json s = nlohmann::json::parse(in);
        if (s.contains("status") && s["status"].is_string()) t["status"] = s["status"];
        t["stop_reason"] = s.value("stop_reason", "");
        for (const auto& k : keys)
          if (s.contains(k) && s[k].is_number()) {
            values[k].push_back(s[k].get<double>());
            t[k] = s[k];
          }
      } catch (const std::exception& e) {
        t["error"] = std::string("unreadable summary.json: ") + e.what();
      }
    } else {
      t["error"] = "no summary.json";
    }
    all.push_back(t);
  }
  nlohmann::ordered_json agg;
  agg["trials"] = o.trials;
  agg["failed"] = failed;
  agg["stopped"] = stopped;
  agg["seed"] = o.seed;
  std::string table = "| metric | mean | sd | n |\n|---|---|---|---|\n";
  for (const auto& k : keys) {
    const auto& v = values[k];
    double m = 0, sd = 0;
    for (double x : v) m += x;
    if (!v.empty()) m /= static_cast<double>(v.size());
    for (double x : v) sd += (x - m) * (x - m);
    if (v.size() > 1) sd = std::sqrt(sd / static_cast<double>(v.size() - 1));
    agg["mean"][k] = m;
    agg["sd"][k] = sd;
    table += fmt::format("| {} | {:.3f} | {:.3f} | {} |\n", k, m, sd, v.size());
  }
  agg["per_trial"] = all;
  {
    std::ofstream f(fs::path(o.output) / "trials.json");
    f << agg.dump(2) << "\n";
  }
  {
    std::ofstream f(fs::path(o.output) / "trials.md");
    f << table;
  }
  std::printf("%d trials (%d failed, %d stopped), seeds %lld..%lld, results in %s\n%s", o.trials, failed, stopped,
              o.seed, o.seed + o.trials - 1, o.output.c_str(), table.c_str());
  for (const auto& t : all)
    if (t["status"] != "completed" && t["status"] != "duration")
      std::printf("  trial %d (seed %lld): %s%s\n", t["trial"].get<int>(), t["seed"].get<long long>(),
                  t["status"].get<std::string>().c_str(), t.value("ran", true) ? "" : " (not run)");
  if (interrupted) return mppi::exit_code::kStopped;
  return failed ? mppi::exit_code::kTrialsFailed : mppi::exit_code::kOk;
}

}  // namespace mppi_run
