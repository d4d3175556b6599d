// registry_options.hpp - the two registry search setups the tests use, so that
// a test never picks up plugins from MPPI_PLUGIN_PATH or an installed copy.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "mppi/registry.hpp"

namespace mppi_test {

/// The plugins this build made (build/lib/mppi/plugins) and nothing else:
/// no MPPI_PLUGIN_PATH, no install prefix.
inline mppi::RegistryOptions build_tree_only() {
  mppi::RegistryOptions o;
  o.use_environment = false;
  o.use_install_prefix = false;
  return o;
}

/// Only the given directories or library files: no environment, no build
/// tree, no install prefix.
inline mppi::RegistryOptions only_paths(std::vector<std::string> paths) {
  mppi::RegistryOptions o;
  o.plugin_paths = std::move(paths);
  o.use_environment = false;
  o.use_build_tree = false;
  o.use_install_prefix = false;
  return o;
}

}  // namespace mppi_test
