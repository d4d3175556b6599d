// mppi/config.hpp - the YAML pipeline description.
//
// load_pipeline() parses the file (duplicate keys rejected, unknown keys
// reported with the nearest valid one), applies `--set a.b.c=value`
// overrides, validates the core's own sections (controller, mission, run)
// and keeps each plugin instance's parameter namespace for apply_parameters(),
// which validates it against the plugin's declarations before the plugin sees
// anything. Every error is a ConfigError whose what() is one line:
//   "<file>:<line>:<column>: <key.path>: <cause>[; did you mean '<x>'?]"
// (line and column 1-based; for a missing key, the parent's position).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mppi/mission.hpp"
#include "mppi/parameters.hpp"
#include "mppi/settings.hpp"

namespace mppi {

struct SourceMark {
  std::string file;
  int line = 0;    ///< 1-based, 0 = unknown
  int column = 0;  ///< 1-based
  std::string str() const;  ///< "file:line:column" (or "file" when unknown)
};

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const SourceMark& mark, const std::string& key_path, const std::string& cause);
  const SourceMark& mark() const { return mark_; }
  const std::string& key_path() const { return key_path_; }
  const std::string& cause() const { return cause_; }

 private:
  SourceMark mark_;
  std::string key_path_;
  std::string cause_;
};

/// A plugin instance's parameter namespace (opaque; holds the YAML subtree).
class ParamsNode;

struct InstanceConfig {
  std::string role;       ///< "dynamics", "sampler", "smoother", "parameterization", "cost", "world", "map", "transport", "reference"
  std::string name;       ///< instance name ("navigation" for costs, else the role)
  std::string plugin;     ///< plugin name as in the registry
  double weight = 1.0;    ///< costs only
  SourceMark mark;        ///< position of the instance's mapping
  std::string key_path;   ///< "costs[0]" style path used in errors, e.g. "costs.navigation"
  std::shared_ptr<const ParamsNode> params;  ///< may be null (no params given)
  bool present = false;   ///< the section was given in the file (or defaulted by the core)
  /// transport and map only: decorators wrapping this instance, innermost first
  /// (YAML `decorators: [{plugin: P, params: {...}}, ...]`).
  std::vector<InstanceConfig> decorators;
};

/// An instance made in code (e.g. the fault injection decorator of
/// `mppi_run --faults`): `params_yaml` is a YAML mapping of the plugin's
/// parameters ("" for none), checked against the plugin's declarations when
/// the pipeline is built. Throws ConfigError on malformed YAML.
InstanceConfig make_instance(const std::string& role, const std::string& key_path, const std::string& plugin,
                             const std::string& params_yaml);

/// run.foxglove: the live Foxglove WebSocket server (docs/observability.md).
struct FoxgloveSettings {
  bool enabled = false;              ///< the `foxglove` key is present
  int port = 8765;                   ///< TCP port; 0 = any free port (logged)
  std::string address = "127.0.0.1"; ///< IPv4/IPv6 address to bind
  bool allow_remote = false;         ///< required for an address that is not loopback
};

struct RunSettings {
  double duration = 0.0;        ///< [s] of (simulated or wall) time; 0 = until the transport finishes
  std::string output;           ///< output folder ("" = none unless --output)
  bool plots = true;            ///< make the PNG figures after a run
  bool save_maps = true;        ///< write map snapshots into <output>/maps/
  double map_snapshot_period = 5.0;  ///< [s] between discovered-map snapshots
  std::string log_level = "info";
  /// Recording of the run into <output>/run.mcap (docs/observability.md):
  /// "auto" records with a simulated-clock transport, "mcap" always, "none" never.
  std::string record = "auto";
  FoxgloveSettings foxglove;
};

struct PipelineConfig {
  std::string file;                       ///< absolute path of the YAML
  std::string dir;                        ///< its folder (relative paths resolve here)
  std::vector<std::string> plugin_paths;  ///< absolute
  ControllerSettings controller;
  InstanceConfig dynamics;                ///< required
  InstanceConfig sampler;                 ///< default {plugin: gaussian}
  InstanceConfig smoother;                ///< default {plugin: none}
  /// optional (present == false): the optimizer's own direct path; else e.g.
  /// {plugin: smooth} or {plugin: spline} (mppi/parameterization.hpp)
  InstanceConfig parameterization;
  std::vector<InstanceConfig> costs;      ///< at least one
  InstanceConfig world;                   ///< optional (present == false)
  InstanceConfig map;                     ///< optional
  InstanceConfig transport;               ///< default {plugin: model_sim}
  InstanceConfig reference;               ///< default {plugin: goal_sequence} with a mission, else absent
  bool has_mission = false;
  MissionSpec mission;
  RunSettings run;
  /// The effective configuration (overrides applied) as YAML text, and as
  /// JSON text (for summary.json's "config").
  std::string effective_yaml;
  std::string effective_json;
};

/// Largest pipeline file load_pipeline() reads (bytes); a larger file, or one
/// that is not a regular file (a FIFO, /dev/zero), is a ConfigError.
constexpr std::size_t kMaxConfigFileBytes = std::size_t{16} << 20;

/// Parses and validates. Throws ConfigError. `overrides` are "a.b.c=value"
/// strings (value parsed as YAML scalar/flow: `--set costs.navigation.weight=2`,
/// `--set mission.goals=[[1,2,3]]`); a cost instance is addressed by its name.
PipelineConfig load_pipeline(const std::string& path,
                             const std::vector<std::string>& overrides = {});
/// Same on text already in memory (`filename` is used in messages only).
PipelineConfig parse_pipeline(const std::string& text, const std::string& filename,
                              const std::vector<std::string>& overrides = {});

/// Validates an instance's parameters against a plugin's declarations (type,
/// range, choices, sizes, required, unknown keys with a suggestion) and only
/// then assigns every value (defaults for the ones not given). Throws
/// ConfigError pointing at the offending key.
void apply_parameters(const InstanceConfig& inst, const ParameterDeclarer& declared);

/// Parses one value of a declared parameter from YAML text (scalar or flow,
/// e.g. "2.5", "[1, 2]") and checks it against the declaration; `name` is
/// used in the message. Throws ConfigError.
ParamValue parse_parameter_value(const ParamSpec& spec, const std::string& yaml_text, const std::string& name);

/// Nearest candidate by edit distance, or "" when none is close.
std::string nearest_match(const std::string& word, const std::vector<std::string>& candidates);

/// Declarations of the core's own sections, "controller", "mission" or "run"
/// (defaults, ranges, units, descriptions; `assign` is empty), for
/// documentation and `describe` tools. Unknown section: empty.
std::vector<ParamSpec> core_section_specs(const std::string& section);

}  // namespace mppi
