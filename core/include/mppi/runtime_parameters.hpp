// mppi/runtime_parameters.hpp - every plugin parameter of a built pipeline,
// by name, and the one way to change one while it runs.
//
// Names are the instance's key path and the parameter's name:
// "costs.navigation.w_collision", "dynamics.mass", "sampler.sigma"
// ("costs.navigation.params.w_collision", the YAML path, is accepted too).
// set() takes only parameters declared `.dynamic()`: it validates the value
// exactly as the YAML loader does (type, range, choices, size), writes the
// member and calls the plugin's on_parameter_changed(); a plugin that refuses
// gets its previous value back, and the caller gets the reason in one line.
// Nothing else changes on failure. Not thread-safe by itself: the executive
// applies changes between two control cycles (Executive::set_parameter()),
// so the CPU and the CUDA backend see a new value from the next iteration on
// (a CUDA part reads its parameters from its refresh slice, written in
// before_replay()).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/parameters.hpp"
#include "mppi/plugin.hpp"

namespace mppi {

class RuntimeParameters {
 public:
  struct Entry {
    std::string name;      ///< "costs.navigation.w_collision"
    std::string instance;  ///< "costs.navigation"
    std::string plugin;    ///< the plugin's name
    ParamSpec* spec = nullptr;
    Plugin* owner = nullptr;
  };

  /// Keeps an instance's declarations (the pipeline builder calls it for
  /// every plugin it makes). `owner` must outlive this object's use (the
  /// pipeline clears its parameters before it releases its plugins).
  void add(const std::string& instance, const std::string& plugin, Plugin* owner,
           std::unique_ptr<ParameterDeclarer> declared);
  void clear() {
    entries_.clear();
    declared_.clear();
  }

  const std::vector<Entry>& entries() const { return entries_; }
  /// The entry named `name` (key path with or without ".params"), or null.
  const Entry* find(const std::string& name) const;

  /// Changes a dynamic parameter. False + one-line reason (unknown name with
  /// the nearest one, read-only, invalid value, refused by the plugin);
  /// nothing changed then.
  bool set(const std::string& name, const ParamValue& value, std::string* why);
  /// The same with the value as YAML text ("2.5", "[1, 2, 3]").
  bool set_yaml(const std::string& name, const std::string& text, std::string* why);

 private:
  std::vector<std::unique_ptr<ParameterDeclarer>> declared_;
  std::vector<Entry> entries_;
};

}  // namespace mppi
