#include "run_folder.hpp"

#include <algorithm>
#include <filesystem>
#include <regex>

#include <fmt/format.h>

namespace fs = std::filesystem;

namespace mppi::apps {
namespace {

// What mppi_run, mppi_sim, their plugins and the figure script write into a run folder.
const char* const kFiles[] = {"summary.json",      "summary.json.tmp", "timing.csv",    "trajectory.csv",
                              "log.txt",           "run.yaml",         "run.yaml.tmp",  "trials.json",
                              "trials.md",         "world_primitives.txt", "trajectory_3d.png", "top_view.png",
                              "map_layer.png",     "states.png",       "run.mcap"};

bool known_file(const std::string& name) {
  return std::find(std::begin(kFiles), std::end(kFiles), name) != std::end(kFiles);
}
bool trial_folder(const std::string& name) {
  static const std::regex re("trial_[0-9]{3,}");
  return std::regex_match(name, re);
}
bool grid_file(const std::string& name) {
  return name.size() > 5 && name.compare(name.size() - 5, 5, ".grid") == 0;
}

// Removes the project's files under `dir` (maps/*.grid, trial folders, replay/
// recursively) and the folders that are empty afterwards.
bool remove_run(const fs::path& dir, std::string* error) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool is_dir = e.is_directory(ec) && !e.is_symlink(ec);
    if (is_dir && (trial_folder(name) || name == "replay")) {
      if (!remove_run(e.path(), error)) return false;
    } else if (is_dir && name == "maps") {
      for (const auto& m : fs::directory_iterator(e.path(), ec))
        if (m.is_regular_file(ec) && grid_file(m.path().filename().string())) fs::remove(m.path(), ec);
    } else if (!is_dir && known_file(name)) {
      fs::remove(e.path(), ec);
    } else {
      continue;
    }
    if (ec) {
      if (error) *error = fmt::format("cannot remove '{}' of the earlier run: {}", e.path().string(), ec.message());
      return false;
    }
    if (is_dir && fs::is_empty(e.path(), ec)) fs::remove(e.path(), ec);
  }
  return true;
}

}  // namespace

std::vector<std::string> earlier_run_files(const std::string& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return found;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const bool is_dir = e.is_directory(ec);
    // log.txt alone is not an earlier run: mppi_run --trials opens it before the trial starts.
    if ((is_dir && (trial_folder(name) || name == "maps" || name == "replay")) ||
        (!is_dir && known_file(name) && name != "log.txt"))
      found.push_back(name);
  }
  std::sort(found.begin(), found.end());
  return found;
}

bool prepare_output(const std::string& dir, bool force, std::string* error) {
  const std::vector<std::string> found = earlier_run_files(dir);
  if (found.empty()) return true;
  if (!force) {
    std::string list;
    for (std::size_t i = 0; i < found.size() && i < 4; ++i) list += (i ? ", " : "") + found[i];
    if (found.size() > 4) list += fmt::format(", ... ({} in all)", found.size());
    if (error)
      *error = fmt::format("output folder '{}' holds an earlier run ({}); pass --force to replace it "
                           "(only the files of the earlier run are removed), or choose another --output",
                           dir, list);
    return false;
  }
  return remove_run(dir, error);
}

}  // namespace mppi::apps
