// mppi/executive_controls.hpp - what the executive lets its transport see and
// change while it runs: the parameters of every plugin, the controller's
// settings, and work done between two control cycles. A ROS 2 node in the
// transport serves them (parameter services, lifecycle: docs/ros2.md).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "mppi/parameters.hpp"
#include "mppi/runtime_parameters.hpp"

namespace mppi {

class ExecutiveControls {
 public:
  virtual ~ExecutiveControls() = default;
  /// Every plugin parameter of the pipeline. Its values change only inside
  /// run_between_cycles(): read them there, or before the loop runs.
  virtual RuntimeParameters& parameters() = 0;
  /// The controller's settings (YAML `controller:`) as declarations whose
  /// default and current value are the configured values. Fixed for the run.
  virtual const std::vector<std::unique_ptr<ParamSpec>>& controller_settings() const = 0;
  /// Runs fn between two control cycles while the loop runs (at once, on the
  /// caller's thread, otherwise); waits at most timeout_s. Returns fn's
  /// result, or false + why when the loop did not take it in time (fn then
  /// never runs).
  virtual bool run_between_cycles(const std::function<bool(std::string*)>& fn, std::string* why,
                                  double timeout_s) = 0;
};

}  // namespace mppi
