// managed_node.hpp - mppi_run as a ROS 2 managed node (docs/ros2.md,
// "Lifecycle"): a pipeline whose transport is `dds` with `lifecycle: true`.
//
// The node (its DDS participant, the lifecycle services, transition_event and
// the bond) lives as long as the process, with the identity the YAML gives at
// start (transport domain_id, namespace, node_name and network settings).
// configure reads the YAML file again as it is on disk (with the command
// line's --set), builds the pipeline and starts its control loop (which
// estimates and optimizes, and commands only while active); a YAML or build
// error fails the transition (back to unconfigured, one line logged and kept
// as the node's last error). cleanup and shutdown end the loop (summary.json
// of that run) and destroy the pipeline. A loop that ends on its own (a plugin
// failing persistently, the lock-step partner lost, the simulator finished)
// is an error: errorprocessing, on_error destroys the pipeline, unconfigured.
#pragma once

#include <string>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/executive.hpp"

namespace mppi_run {

struct ManagedNodeOptions {
  std::string config;               ///< the YAML file, read again on every configure
  std::vector<std::string> sets;    ///< --set overrides, applied on every configure
  mppi::ExecutiveOptions executive; ///< for every pipeline built (handle_signals is managed here)
};

/// True when `cfg` describes a managed node (transport plugin `dds` with
/// `lifecycle: true`). Throws mppi::ConfigError for a bad transport section.
bool is_managed_node(const mppi::PipelineConfig& cfg, bool use_build_tree, std::string* error);

/// Serves the node until shutdown (exit 0) or SIGINT/SIGTERM (130).
int run_managed_node(const mppi::PipelineConfig& first, const ManagedNodeOptions& options);

}  // namespace mppi_run
