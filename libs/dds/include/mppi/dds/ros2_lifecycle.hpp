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
// (success false, nothing changes). A hook that fails sends the node back to
// the state it started from (on_*_failure). Hooks run on the ServiceHost's thread.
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
};
const char* lifecycle_state_label(std::uint8_t state);

class Lifecycle {
 public:
  /// What each transition does; each returns false + one line to refuse
  /// (null: nothing to do).
  struct Hooks {
    std::function<bool(std::string*)> configure, activate, deactivate, cleanup, shutdown;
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

}  // namespace dds
}  // namespace mppi
