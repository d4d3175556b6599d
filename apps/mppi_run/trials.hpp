// Multi-trial runs of mppi_run: each trial is a child process (isolation: a
// crash or a hang of one trial cannot take the others down).
#pragma once
#include <string>
#include <vector>

namespace mppi_run {

struct TrialOptions {
  std::string self;                  ///< path of the mppi_run executable
  std::vector<std::string> base_args;  ///< CONFIG and pass-through options
  std::string output;                ///< parent folder; trial i writes <output>/trial_<i>
  int trials = 1;
  long long seed = 1;
  int jobs = 1;
  bool quiet = false;
};

/// Runs the trials, prints a progress bar and the mean +- sd table, writes
/// <output>/trials.json and <output>/trials.md. Returns the process exit code.
int run_trials(const TrialOptions& o);

}  // namespace mppi_run
