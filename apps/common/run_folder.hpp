// The output folder policy of mppi_run and mppi_sim (docs/robustness.md, "Output folders"):
// a folder that holds files of an earlier run (names this project writes) is
// refused; with --force those files are removed first (only those: any other
// file in the folder stays), so nothing of the earlier run is left beside the
// new one.
#pragma once
#include <string>
#include <vector>

namespace mppi::apps {

/// The project's files and folders found in `dir` (top level; empty when
/// `dir` does not exist or holds none).
std::vector<std::string> earlier_run_files(const std::string& dir);

/// True when the run may write into `dir`. Without `force`, false + a
/// one-line reason when `dir` holds an earlier run; with `force` that run's
/// files are removed (false + reason when one cannot be).
bool prepare_output(const std::string& dir, bool force, std::string* error);

}  // namespace mppi::apps
