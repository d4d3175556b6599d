// ros2_lifecycle.cpp - see mppi/dds/ros2_lifecycle.hpp.
#include "mppi/dds/ros2_lifecycle.hpp"

#include <chrono>
#include <map>
#include <mutex>
#include <random>

#include <fmt/format.h>

#include "bond/msg/StatusPubSubTypes.h"
#include "mppi/dds/wire.hpp"
#include "mppi/log_text.hpp"

namespace mppi {
namespace dds {

namespace {

struct TransitionRow {
  std::uint8_t id;
  const char* label;
  std::uint8_t start, via, done;
};
// rcl_lifecycle's default state machine (the transitions a client may request).
constexpr TransitionRow kTransitions[] = {
    {kTransitionConfigure, "configure", kStateUnconfigured, kStateConfiguring, kStateInactive},
    {kTransitionCleanup, "cleanup", kStateInactive, kStateCleaningUp, kStateUnconfigured},
    {kTransitionActivate, "activate", kStateInactive, kStateActivating, kStateActive},
    {kTransitionDeactivate, "deactivate", kStateActive, kStateDeactivating, kStateInactive},
    {kTransitionUnconfiguredShutdown, "shutdown", kStateUnconfigured, kStateShuttingDown, kStateFinalized},
    {kTransitionInactiveShutdown, "shutdown", kStateInactive, kStateShuttingDown, kStateFinalized},
    {kTransitionActiveShutdown, "shutdown", kStateActive, kStateShuttingDown, kStateFinalized},
};

lc::State_ state_msg(std::uint8_t id) {
  lc::State_ s;
  s.id(id);
  s.label(lifecycle_state_label(id));
  return s;
}

lc::TransitionDescription_ description(const TransitionRow& r) {
  lc::TransitionDescription_ d;
  d.transition().id(r.id);
  d.transition().label(r.label);
  d.start_state(state_msg(r.start));
  d.goal_state(state_msg(r.via));
  return d;
}

std::string random_uuid() {
  std::random_device rd;
  std::mt19937_64 g((static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
                    static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::uint8_t b[16];
  for (int i = 0; i < 16; i += 8) {
    const std::uint64_t v = g();
    for (int k = 0; k < 8; ++k) b[i + k] = static_cast<std::uint8_t>(v >> (8 * k));
  }
  b[6] = (b[6] & 0x0f) | 0x40;  // version 4
  b[8] = (b[8] & 0x3f) | 0x80;  // variant 1
  std::string s;
  for (int i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) s += '-';
    s += fmt::format("{:02x}", b[i]);
  }
  return s;
}

}  // namespace

const char* lifecycle_state_label(std::uint8_t s) {
  switch (s) {
    case kStateUnconfigured: return "unconfigured";
    case kStateInactive: return "inactive";
    case kStateActive: return "active";
    case kStateFinalized: return "finalized";
    case kStateConfiguring: return "configuring";
    case kStateCleaningUp: return "cleaningup";
    case kStateShuttingDown: return "shuttingdown";
    case kStateActivating: return "activating";
    case kStateDeactivating: return "deactivating";
    case kStateErrorProcessing: return "errorprocessing";
  }
  return "unknown";
}

Lifecycle::Lifecycle(Hooks hooks, BondOptions bond)
    : hooks_(std::move(hooks)), bond_(bond), instance_id_(random_uuid()) {}

bool Lifecycle::change(std::uint8_t transition, std::string* why) {
  const std::uint8_t from = state_.load();
  const TransitionRow* row = nullptr;
  for (const auto& r : kTransitions)
    if (r.id == transition && r.start == from) row = &r;
  if (!row) {
    refused_.fetch_add(1);
    *why = fmt::format("transition {} is not available in state '{}'", static_cast<int>(transition),
                       lifecycle_state_label(from));
    return false;
  }
  publish_event(row->id, from, row->via);
  state_.store(row->via);
  auto run = [&](const std::function<bool(std::string*)>& hook) { return !hook || hook(why); };
  bool ok = true, error = false;
  try {
    switch (row->id) {
      case kTransitionConfigure: ok = run(hooks_.configure); break;
      case kTransitionCleanup: ok = run(hooks_.cleanup); break;
      case kTransitionActivate: ok = run(hooks_.activate); break;
      case kTransitionDeactivate: ok = run(hooks_.deactivate); break;
      case kTransitionActiveShutdown: ok = run(hooks_.deactivate) && run(hooks_.shutdown); break;
      default: ok = run(hooks_.shutdown); break;
    }
  } catch (const std::exception& e) {
    error = true;
    *why = e.what();
  }
  // on_<x>_success = 10 * x, on_<x>_failure = 10 * x + 1, on_<x>_error = 10 * x + 2 (shutdowns: 50..52).
  const std::uint8_t base = row->id >= kTransitionUnconfiguredShutdown ? 50 : static_cast<std::uint8_t>(10 * row->id);
  if (error) {
    refused_.fetch_add(1);
    last_error_ = *why;
    process_error(static_cast<std::uint8_t>(base + 2), row->via);
    return false;
  }
  const std::uint8_t result = ok ? row->done : from;
  publish_event(static_cast<std::uint8_t>(base + (ok ? 0 : 1)), row->via, result);
  state_.store(result);
  if (!ok) {
    refused_.fetch_add(1);
    last_error_ = *why;
    return false;
  }
  bond_follow_state();
  return true;
}

void Lifecycle::bond_follow_state() {
  if (state_.load() == kStateActive) {
    bonded_.store(bond_.heartbeat_period > 0);
  } else if (bonded_.exchange(false)) {
    heartbeat(false);  // the bond ends
  }
}

void Lifecycle::process_error(std::uint8_t transition, std::uint8_t from) {
  publish_event(transition, from, kStateErrorProcessing);
  state_.store(kStateErrorProcessing);
  std::string why;
  bool ok = false;
  try {
    ok = !hooks_.error || hooks_.error(&why);
  } catch (const std::exception& e) {
    why = e.what();
  }
  if (!ok && !why.empty()) last_error_ = why;
  const std::uint8_t result = ok ? kStateUnconfigured : kStateFinalized;
  publish_event(ok ? kTransitionOnErrorSuccess : kTransitionOnErrorFailure, kStateErrorProcessing, result);
  state_.store(result);
  bond_follow_state();
}

bool Lifecycle::raise_error(const std::string& why) {
  const std::uint8_t from = state_.load();
  if (from != kStateInactive && from != kStateActive) return false;
  last_error_ = why;
  process_error(kTransitionCallbackError, from);
  return true;
}

void Lifecycle::change_state(const lc_srv::ChangeState_Request_& rq, lc_srv::ChangeState_Response_* out) {
  std::uint8_t id = rq.transition().id();
  if (id == kTransitionCreate && !rq.transition().label().empty()) {
    for (const auto& r : kTransitions)
      if (r.start == state_.load() && rq.transition().label() == r.label) id = r.id;
  }
  std::string why;
  out->success(change(id, &why));
  if (!out->success()) last_error_ = why;
}

void Lifecycle::get_state(lc_srv::GetState_Response_* out) const { out->current_state(state_msg(state_.load())); }

void Lifecycle::available_states(lc_srv::GetAvailableStates_Response_* out) const {
  for (std::uint8_t s : {kStateUnconfigured, kStateInactive, kStateActive, kStateFinalized, kStateConfiguring,
                         kStateCleaningUp, kStateShuttingDown, kStateActivating, kStateDeactivating,
                         kStateErrorProcessing})
    out->available_states().push_back(state_msg(s));
}

void Lifecycle::available_transitions(lc_srv::GetAvailableTransitions_Response_* out) const {
  const std::uint8_t s = state_.load();
  for (const auto& r : kTransitions)
    if (r.start == s) out->available_transitions().push_back(description(r));
}

void Lifecycle::transition_graph(lc_srv::GetAvailableTransitions_Response_* out) const {
  for (const auto& r : kTransitions) out->available_transitions().push_back(description(r));
}

void Lifecycle::publish_event(std::uint8_t transition, std::uint8_t start, std::uint8_t goal) {
  if (!events_) return;
  lc::TransitionEvent_ ev;
  ev.timestamp(static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count()));
  ev.transition().id(transition);
  ev.start_state(state_msg(start));
  ev.goal_state(state_msg(goal));
  events_->write(&ev);
}

void Lifecycle::heartbeat(bool active) {
  if (!bond_writer_) return;
  bond::msg::dds_::Status_ st;
  to_wire(Stamp::from_seconds(std::chrono::duration<double>(
                                  std::chrono::system_clock::now().time_since_epoch()).count()),
          &st.header().stamp());
  st.id(node_name_);
  st.instance_id(instance_id_);
  st.active(active);
  st.heartbeat_timeout(static_cast<float>(bond_.heartbeat_timeout));
  st.heartbeat_period(static_cast<float>(bond_.heartbeat_period));
  if (bond_writer_->write(&st)) heartbeats_.fetch_add(1);
}

bool Lifecycle::attach(ServiceHost* host, std::string* error) {
  node_name_ = host->node().options().node_name;
  using namespace lc_srv;
  auto trans = [this](const RequestId&, const GetAvailableTransitions_Request_&,
                      GetAvailableTransitions_Response_* out) {
    available_transitions(out);
    return true;
  };
  auto graph = [this](const RequestId&, const GetAvailableTransitions_Request_&,
                      GetAvailableTransitions_Response_* out) {
    transition_graph(out);
    return true;
  };
  const ServiceOptions o;
  if (!host->add_server<ChangeState_Request_PubSubType, ChangeState_Response_PubSubType>(
          "~/change_state", [this](const RequestId&, const auto& rq, auto* out) { change_state(rq, out); return true; },
          o, error) ||
      !host->add_server<GetState_Request_PubSubType, GetState_Response_PubSubType>(
          "~/get_state", [this](const RequestId&, const auto&, auto* out) { get_state(out); return true; }, o,
          error) ||
      !host->add_server<GetAvailableStates_Request_PubSubType, GetAvailableStates_Response_PubSubType>(
          "~/get_available_states",
          [this](const RequestId&, const auto&, auto* out) { available_states(out); return true; }, o, error) ||
      !host->add_server<GetAvailableTransitions_Request_PubSubType, GetAvailableTransitions_Response_PubSubType>(
          "~/get_available_transitions", trans, o, error) ||
      !host->add_server<GetAvailableTransitions_Request_PubSubType, GetAvailableTransitions_Response_PubSubType>(
          "~/get_transition_graph", graph, o, error))
    return false;
  events_ = host->node().make_writer<lc::TransitionEvent_PubSubType>(
      ros_name(host->node().options().node_namespace, node_name_, "~/transition_event"), services_qos(), error);
  if (!events_) return false;
  if (bond_.heartbeat_period > 0) {
    QosSpec q;
    q.reliable = true;
    q.depth = 5;
    bond_writer_ = host->node().make_writer<bond::msg::dds_::Status_PubSubType>("bond", q, error);
    if (!bond_writer_) return false;
    host->add_periodic(bond_.heartbeat_period, [this] {
      if (bonded_.load()) heartbeat(true);
    });
  }
  return true;
}

namespace {
std::mutex& managed_mutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, ManagedNode*>& managed_nodes() {
  static std::map<std::string, ManagedNode*> m;
  return m;
}
}  // namespace

std::string managed_node_key(int domain_id, const std::string& node_namespace, const std::string& node_name) {
  return ros_name(node_namespace, node_name, "~/lifecycle") + "@" + std::to_string(domain_id);
}

void set_managed_node(const std::string& key, ManagedNode* node) {
  std::lock_guard<std::mutex> lk(managed_mutex());
  if (node) managed_nodes()[key] = node;
  else managed_nodes().erase(key);
}

ManagedNode* find_managed_node(const std::string& key) {
  std::lock_guard<std::mutex> lk(managed_mutex());
  auto it = managed_nodes().find(key);
  return it == managed_nodes().end() ? nullptr : it->second;
}

}  // namespace dds
}  // namespace mppi
