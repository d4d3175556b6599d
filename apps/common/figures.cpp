#include "figures.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>

namespace fs = std::filesystem;

namespace mppi::apps {

namespace {
std::string find_plot_script() {
  for (const char* dir : {MPPI_SOURCE_SCRIPTS_DIR, MPPI_INSTALL_SCRIPTS_DIR}) {
    const fs::path p = fs::path(dir) / "plot_run.py";
    std::error_code ec;
    if (fs::exists(p, ec)) return p.string();
  }
  return "";
}
}  // namespace

void make_figures(const std::string& out, bool quiet, const char* program) {
  const std::string script = find_plot_script();
  if (script.empty()) {
    std::fprintf(stderr, "%s: plot_run.py not found; skipping figures\n", program);
    return;
  }
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = fmt::format("'{}' '{}' '{}'{}", python, script, out, quiet ? " >/dev/null 2>&1" : "");
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "%s: plotting failed (%s)\n", program, cmd.c_str());
}

}  // namespace mppi::apps
