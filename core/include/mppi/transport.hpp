// mppi/transport.hpp - how the controller meets the world.
//
// A transport delivers state estimates (and optionally goals) and takes
// commands. It is either a simulator that the executive steps in lock-step
// simulated time, or a connection to the outside (DDS) that runs against the
// wall clock or a received clock. Conversions between vectors and messages
// come from the dynamics plugin (InitContext::dynamics): a transport knows no
// vehicle model. InitContext gives transports: dynamics, mission, map, world,
// geometry, output_dir, seed.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

class ExecutiveControls;

enum class ClockMode {
  kSimulated,  ///< the executive calls advance_to(); time is the transport's
  kWall,       ///< the executive paces itself on the steady clock
};

struct StateSample {
  double time = 0.0;           ///< stamp on the transport's clock [s]
  const float* x = nullptr;    ///< nx values, owned by the transport until the next call
  bool fresh = false;          ///< a new sample since the last call
};

struct CommandOut {
  double time = 0.0;              ///< time of the state it was computed from [s]
  double computation_time = 0.0;  ///< measured seconds from state to command
  const float* u = nullptr;       ///< nu values (u_0)
  bool failsafe = false;          ///< this is a failsafe command
};

/// Diagnostics of one iteration; pointers are valid during the call only.
struct IterationReport {
  std::uint64_t iteration = 0;
  double time = 0.0;
  double iteration_ms = 0.0;
  double effective_sample_size = 0.0;
  double min_cost = 0.0;
  double mean_cost = 0.0;
  int failsafe_state = 0;            ///< 0 nominal, 1 failsafe
  const float* nominal_states = nullptr;  ///< (T+1) x nx, contiguous per step
  int horizon = 0;
  int nx = 0;
  const Reference* reference = nullptr;
  /// Optional subsample of the sampled rollouts for visualisation:
  /// rollout_count x (horizon + 1) x nx, contiguous per rollout (null if none).
  const float* rollout_states = nullptr;
  int rollout_count = 0;
};

class Transport : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kTransport; }

  virtual ClockMode clock_mode() const = 0;
  /// Open connections or set up the plant. Throw PluginError on failure.
  virtual void start() {}
  /// Current time on the transport's clock [s].
  virtual double now() const = 0;
  /// Latest state estimate (x == nullptr if none yet).
  virtual StateSample latest_state() = 0;
  /// A new goal received from outside, if any (handed to the reference provider).
  virtual bool poll_goal(Pose* goal) { (void)goal; return false; }
  /// A new path received from outside, if any (handed to the reference provider);
  /// *path keeps its capacity between calls.
  virtual bool poll_path(std::vector<Pose>* path) { (void)path; return false; }
  /// A speed limit received from outside (e.g. Nav2's speed_limit topic)
  /// [m/s], 0: none. Read once per cycle on the control thread (must not
  /// lock or allocate): the cycle's Reference::speed_limit is the lower of it
  /// and the reference provider's.
  virtual double speed_limit() const { return 0.0; }
  /// Deliver the command (a simulator applies it after computation_time).
  virtual void send_command(const CommandOut& cmd) = 0;
  /// Lock-step only: run the world until time t.
  virtual void advance_to(double t) { (void)t; }
  /// Diagnostics after each iteration; copy what you need, publish elsewhere.
  virtual void report(const IterationReport& r) { (void)r; }
  /// True when the world says the run is over (collision, landed, ...).
  virtual bool finished(std::string* reason) const { (void)reason; return false; }
  /// Flush outputs (called on normal end, SIGINT and errors).
  virtual void stop() {}
  /// Per-run figures for summary.json (e.g. n_collisions, distance_m).
  virtual std::vector<Metric> metrics() const { return {}; }
  /// Simulators: the true state (dynamics' layout) for evaluation, else null.
  virtual const float* true_state() const { return nullptr; }
  /// The executive's controls (mppi/executive_controls.hpp), given once after
  /// init() and before start(), and once more as null before the executive
  /// goes: from then on the transport must not use them (nor be using them).
  virtual void attach_controls(ExecutiveControls* controls) { (void)controls; }

  /// A decorator wraps another transport (transport.decorators in YAML, or
  /// `mppi_run --faults`): non-null here, it receives the inner transport,
  /// already initialised, before its own init().
  virtual class TransportDecorator* as_decorator() { return nullptr; }
};

/// A transport that forwards to an inner one and changes some of what passes
/// through (fault injection, recording, rate limiting...). Every call it does
/// not override goes to the inner transport unchanged.
class TransportDecorator : public Transport {
 public:
  TransportDecorator* as_decorator() final { return this; }
  void set_inner(std::shared_ptr<Transport> inner) { inner_ = std::move(inner); }
  Transport& inner() const { return *inner_; }

  ClockMode clock_mode() const override { return inner_->clock_mode(); }
  void start() override { inner_->start(); }
  double now() const override { return inner_->now(); }
  StateSample latest_state() override { return inner_->latest_state(); }
  bool poll_goal(Pose* goal) override { return inner_->poll_goal(goal); }
  bool poll_path(std::vector<Pose>* path) override { return inner_->poll_path(path); }
  double speed_limit() const override { return inner_->speed_limit(); }
  void send_command(const CommandOut& cmd) override { inner_->send_command(cmd); }
  void advance_to(double t) override { inner_->advance_to(t); }
  void report(const IterationReport& r) override { inner_->report(r); }
  bool finished(std::string* reason) const override { return inner_->finished(reason); }
  void stop() override { inner_->stop(); }
  std::vector<Metric> metrics() const override { return inner_->metrics(); }
  const float* true_state() const override { return inner_->true_state(); }
  void attach_controls(ExecutiveControls* c) override { inner_->attach_controls(c); }

 protected:
  std::shared_ptr<Transport> inner_;
};

}  // namespace mppi
