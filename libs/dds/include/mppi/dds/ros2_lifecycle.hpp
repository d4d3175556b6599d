// mppi/dds/ros2_lifecycle.hpp - a ROS 2 managed node's lifecycle on the
// wire (rcl_lifecycle's services and topic) and the bond heartbeat that
// Nav2's lifecycle manager expects.
//
// Services (under the node, "~/"): change_state (lifecycle_msgs/ChangeState),
// get_state, get_available_states, get_available_transitions and
// get_transition_graph (GetAvailableTransitions); topic ~/transition_event
// (TransitionEvent, one per state change: configure gives
// unconfigured -> configuring and configuring -> inactive).
//
// The state machine is rcl_lifecycle's default one: unconfigured --configure-->
// inactive --activate--> active --deactivate--> inactive --cleanup-->
// unconfigured, and shutdown from each of the three to finalized. A
// transition request names the transition by id, or by label when the id is
// 0 (TRANSITION_CREATE); one not available in the current state is refused
// (success false, nothing changes). A hook that fails (returns false) sends the
// node back to the state it started from (on_<x>_failure). A hook that throws
// is an error (on_<x>_error): the node enters errorprocessing and runs the
// `error` hook (on_error), which ends in unconfigured when it succeeds
// (on_error_success) and in finalized when it fails or throws
// (on_error_failure). An error while a primary state holds (inactive, active:
// the program's own work failed) enters errorprocessing the same way through
// raise_error(); its transition_event carries TRANSITION_CALLBACK_ERROR (99),
// as rcl_lifecycle defines no transition for it. Hooks run on the
// ServiceHost's thread.
//
// Bond (bond/msg/Status on the relative topic `bond`, reliable, volatile, keep
// last 5): from activation on the node publishes every `heartbeat_period` s
// {id: node name, instance_id: a random UUID, active: true,
// heartbeat_timeout, heartbeat_period}; on deactivation, cleanup and shutdown
// it publishes active = false once and stops. heartbeat_period 0 turns the
// bond off (the lifecycle manager then needs bond_timeout 0).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "lifecycle_msgs/msg/TransitionEventPubSubTypes.h"
#include "lifecycle_msgs/srv/ChangeStatePubSubTypes.h"
#include "lifecycle_msgs/srv/GetAvailableStatesPubSubTypes.h"
#include "lifecycle_msgs/srv/GetAvailableTransitionsPubSubTypes.h"
#include "lifecycle_msgs/srv/GetStatePubSubTypes.h"
#include "mppi/dds/service.hpp"

namespace mppi {
namespace dds {

namespace lc = lifecycle_msgs::msg::dds_;
namespace lc_srv = lifecycle_msgs::srv::dds_;

enum LifecycleState : std::uint8_t {
  kStateUnknown = 0, kStateUnconfigured = 1, kStateInactive = 2, kStateActive = 3, kStateFinalized = 4,
  kStateConfiguring = 10, kStateCleaningUp = 11, kStateShuttingDown = 12, kStateActivating = 13,
  kStateDeactivating = 14, kStateErrorProcessing = 15,
};
enum LifecycleTransition : std::uint8_t {
  kTransitionCreate = 0, kTransitionConfigure = 1, kTransitionCleanup = 2, kTransitionActivate = 3,
  kTransitionDeactivate = 4, kTransitionUnconfiguredShutdown = 5, kTransitionInactiveShutdown = 6,
  kTransitionActiveShutdown = 7,
  kTransitionOnErrorSuccess = 60, kTransitionOnErrorFailure = 61, kTransitionCallbackError = 99,
};
const char* lifecycle_state_label(std::uint8_t state);

class Lifecycle {
 public:
  /// What each transition does; each returns false + one line to refuse
  /// (null: nothing to do) and throws for an error (errorprocessing).
  /// `error` is on_error: true ends in unconfigured, false in finalized.
  struct Hooks {
    std::function<bool(std::string*)> configure, activate, deactivate, cleanup, shutdown, error;
  };
  struct BondOptions {
    double heartbeat_period = 0.1;   ///< s; 0 = no bond
    double heartbeat_timeout = 4.0;  ///< s, announced in the Status
  };

  Lifecycle(Hooks hooks, BondOptions bond);

  /// Makes the five servers, the transition_event and bond writers and the
  /// heartbeat task. False + one line.
  bool attach(ServiceHost* host, std::string* error);

  /// The current primary state (any thread).
  std::uint8_t state() const { return state_.load(); }
  /// Runs a transition (handler thread or before attach). True on success.
  bool change(std::uint8_t transition, std::string* why);
  /// An error while inactive or active (handler thread): errorprocessing,
  /// the error hook, then unconfigured or finalized. False (nothing done) in
  /// any other state.
  bool raise_error(const std::string& why);

  // Handlers (public for tests and the fuzz target).
  void change_state(const lc_srv::ChangeState_Request_& rq, lc_srv::ChangeState_Response_* out);
  void get_state(lc_srv::GetState_Response_* out) const;
  void available_states(lc_srv::GetAvailableStates_Response_* out) const;
  void available_transitions(lc_srv::GetAvailableTransitions_Response_* out) const;
  void transition_graph(lc_srv::GetAvailableTransitions_Response_* out) const;

  std::uint64_t transitions_refused() const { return refused_.load(); }
  std::uint64_t heartbeats() const { return heartbeats_.load(); }
  const std::string& last_error() const { return last_error_; }

 private:
  void publish_event(std::uint8_t transition, std::uint8_t start, std::uint8_t goal);
  /// errorprocessing entered by `transition` from `from`: on_error, then the end state.
  void process_error(std::uint8_t transition, std::uint8_t from);
  void bond_follow_state();
  void heartbeat(bool active);

  Hooks hooks_;
  BondOptions bond_;
  std::atomic<std::uint8_t> state_{kStateUnconfigured};
  std::atomic<bool> bonded_{false};
  std::string node_name_, instance_id_, last_error_;
  fdds::DataWriter* events_ = nullptr;
  fdds::DataWriter* bond_writer_ = nullptr;
  std::atomic<std::uint64_t> refused_{0}, heartbeats_{0};
};

/// A managed node whose lifecycle the program runs around the pipelines it
/// builds on configure and destroys on cleanup (mppi_run): the `dds`
/// transport of such a pipeline, with `lifecycle: true` and the same domain,
/// namespace and node name, serves no lifecycle of its own; it follows this
/// one (commands only while active) and ends its run when end_run says so.
/// Registered per process (this library is shared by the program and its
/// plugins).
struct ManagedNode {
  Lifecycle* lifecycle = nullptr;
  /// Control thread: true + the stop reason when the current run is to end
  /// ("lifecycle cleanup", "lifecycle shutdown").
  std::function<bool(std::string*)> end_run;
};
std::string managed_node_key(int domain_id, const std::string& node_namespace, const std::string& node_name);
/// Registers (null: removes) the managed node under `key`.
void set_managed_node(const std::string& key, ManagedNode* node);
/// The managed node registered under `key`, or null.
ManagedNode* find_managed_node(const std::string& key);

}  // namespace dds
}  // namespace mppi
