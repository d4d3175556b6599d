// mppi/reference.hpp - the reference role: what the costs track.
//
// A reference provider turns the mission description (InitContext::mission),
// the current state and the inputs a transport receives (goals, paths) into
// the Reference every cost reads (mppi/types.hpp). It runs once per control
// cycle on the control thread, before the map update and the optimizer.
// Built-ins: `goal_sequence` (the mission's goals in order, with a tolerance;
// domain behaviour, such as what happens after the last goal or a heading rule, are its
// parameters) and `path` (a path of poses, from a file or a transport, with
// progress along it).
//
// Domain fields: a provider may declare up to kReferenceExtensionSize named
// float values (extension_names(), fixed after init). Costs, map sources and
// transports look an index up once at init with
// InitContext::reference_extension("name") (-1: not provided) and read
// Reference::extension[index] in the loop; on the GPU the same index reads
// DeviceReference::extension.
//
// InitContext gives reference providers: dynamics, mission (may be null),
// map (may be null), horizon, dt, rate_hz, config_dir.
#pragma once

#include <string>
#include <vector>

#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

/// What the executive hands the provider each cycle (valid during the call).
struct ReferenceInput {
  double time = 0.0;              ///< seconds since the start of the run
  const float* state = nullptr;   ///< current estimate (dynamics' layout)
  Pose pose;                      ///< the estimate's pose (Dynamics::pose())
  bool has_velocity = false;      ///< `velocity` holds the body-frame linear velocity
  std::array<double, 3> velocity{0, 0, 0};  ///< [m/s]
};

class ReferenceProvider : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kReference; }

  /// Names of the extension values this provider fills, at most
  /// kReferenceExtensionSize, [a-z0-9_]; read once after init().
  virtual std::vector<std::string> extension_names() const { return {}; }

  /// Once per cycle: the reference to track now. Must not allocate, lock or
  /// log; the returned object stays valid until the next call.
  virtual const Reference& update(const ReferenceInput& in) = 0;

  /// The last reference update() returned (or the initial one before the first call).
  virtual const Reference& current() const = 0;

  /// A goal received from outside (e.g. a ROS goal topic) replaces the current
  /// goal. Return false with a one-line reason to refuse it. Not hot path.
  virtual bool set_goal(const Pose& goal, std::string* why) {
    (void)goal;
    if (why) *why = "this reference provider takes no external goals";
    return false;
  }
  /// A path received from outside replaces the current one (providers that follow paths).
  virtual bool set_path(const std::vector<Pose>& path, std::string* why) {
    (void)path;
    if (why) *why = "this reference provider takes no paths";
    return false;
  }
  /// Once, after every map source has built its grid and before the first
  /// cycle: InitContext::map and ::world point at the same grids as during
  /// init(), now filled (during init() they are allocated but still empty,
  /// because map sources read the initial reference). A provider that plans
  /// on the map sizes its buffers here. Throw PluginError on failure.
  virtual void on_maps_ready(const InitContext& ctx) { (void)ctx; }
  /// True once the provider considers its task done (every goal reached).
  virtual bool complete() const { return false; }
  /// True when the provider gives the mission up (a goal it cannot reach,
  /// every recovery from a stall failed): the executive ends the run with the
  /// stop reason "mission failed: <why>" (status mission_failed). Checked once
  /// per cycle after update(); write *why only when returning true.
  virtual bool mission_failed(std::string* why) const {
    (void)why;
    return false;
  }
  /// Figures for summary.json (e.g. plans made, recoveries), read once at the end of the run.
  virtual std::vector<Metric> metrics() const { return {}; }
  /// Back to the initial reference (a new run on the same objects).
  virtual void reset() {}
};

}  // namespace mppi
