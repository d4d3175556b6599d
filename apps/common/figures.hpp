// figures.hpp - the PNG figures of a run folder, made by scripts/plot_run.py
// (from the source tree, else the install prefix) with the system python3.
#pragma once

#include <string>

namespace mppi::apps {

/// Runs plot_run.py on `out`; a missing script or a failing plot is one line
/// on stderr prefixed with `program`, never an error of the run.
void make_figures(const std::string& out, bool quiet, const char* program);

}  // namespace mppi::apps
