// mppi/dds/action_server.hpp - a ROS 2 action server on the service layer
// (mppi/dds/service.hpp), as rcl_action puts an action `X` on the wire:
// the services X/_action/send_goal, X/_action/cancel_goal (action_msgs
// CancelGoal), X/_action/get_result, and the topics X/_action/feedback
// (reliable, volatile, keep last 10) and X/_action/status
// (action_msgs/GoalStatusArray, reliable, transient local, keep last 1).
//
// The owner decides (all on the ServiceHost's thread): on_goal accepts or
// rejects a goal (a rejected one is not kept); on_cancel accepts or refuses a
// cancel request for an active goal. It then drives each accepted goal with
// executing(), feedback() and finish() (succeeded, canceled or aborted, with a
// result). A get_result request is answered when its goal ends (at once for
// an ended goal; STATUS_UNKNOWN for an unknown one). The last kKeptGoals ended
// goals are kept for get_result; every change of a goal's status publishes the
// status array.
//
// A: the action's types, e.g.
//   struct FollowPathTypes {
//     using SendGoalRequestPS = nav2_msgs::action::dds_::FollowPath_SendGoal_Request_PubSubType; ...
//   };
// with SendGoalRequestPS, SendGoalResponsePS, GetResultRequestPS,
// GetResultResponsePS, FeedbackMessagePS.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "action_msgs/msg/GoalStatusArrayPubSubTypes.h"
#include "action_msgs/srv/CancelGoalPubSubTypes.h"
#include "mppi/dds/service.hpp"
#include "mppi/dds/wire.hpp"

namespace mppi {
namespace dds {

using GoalId = std::array<std::uint8_t, 16>;

enum GoalStatusCode : std::int8_t {
  kGoalUnknown = 0, kGoalAccepted = 1, kGoalExecuting = 2, kGoalCanceling = 3, kGoalSucceeded = 4,
  kGoalCanceled = 5, kGoalAborted = 6,
};
inline bool goal_terminal(std::int8_t s) { return s == kGoalSucceeded || s == kGoalCanceled || s == kGoalAborted; }

template <class A>
class ActionServer {
 public:
  using SendGoalRequest = typename A::SendGoalRequestPS::type;
  using SendGoalResponse = typename A::SendGoalResponsePS::type;
  using GetResultRequest = typename A::GetResultRequestPS::type;
  using GetResultResponse = typename A::GetResultResponsePS::type;
  using FeedbackMessage = typename A::FeedbackMessagePS::type;
  using Goal = std::decay_t<decltype(std::declval<SendGoalRequest>().goal())>;
  using Result = std::decay_t<decltype(std::declval<GetResultResponse>().result())>;
  using Feedback = std::decay_t<decltype(std::declval<FeedbackMessage>().feedback())>;
  static constexpr std::size_t kKeptGoals = 16;

  struct Callbacks {
    /// Accept (true) or reject a new goal.
    std::function<bool(const GoalId&, const Goal&)> on_goal;
    /// After an accepted goal was answered: start working on it.
    std::function<void(const GoalId&, const Goal&)> on_accepted;
    /// Accept (true) or refuse a cancel request for an active goal.
    std::function<bool(const GoalId&)> on_cancel;
  };

  ActionServer(std::string name, Callbacks cb) : name_(std::move(name)), cb_(std::move(cb)) {}

  /// Makes the three servers and two writers on `host`. False + one line.
  bool attach(ServiceHost* host, std::string* error) {
    host_ = host;
    const std::string base = name_ + "/_action/";
    send_ = host->add_server<typename A::SendGoalRequestPS, typename A::SendGoalResponsePS>(
        base + "send_goal",
        [this](const RequestId&, const SendGoalRequest& rq, SendGoalResponse* out) { return on_send(rq, out); },
        ServiceOptions(), error);
    if (!send_) return false;
    cancel_ = host->add_server<action_msgs::srv::dds_::CancelGoal_Request_PubSubType,
                               action_msgs::srv::dds_::CancelGoal_Response_PubSubType>(
        base + "cancel_goal",
        [this](const RequestId&, const auto& rq, auto* out) { return on_cancel(rq, out); }, ServiceOptions(), error);
    if (!cancel_) return false;
    result_ = host->add_server<typename A::GetResultRequestPS, typename A::GetResultResponsePS>(
        base + "get_result",
        [this](const RequestId& id, const GetResultRequest& rq, GetResultResponse* out) {
          return on_get_result(id, rq, out);
        },
        ServiceOptions(), error);
    if (!result_) return false;
    const std::string full = ros_name(host->node().options().node_namespace, host->node().options().node_name, base);
    feedback_ = host->node().template make_writer<typename A::FeedbackMessagePS>(full + "feedback", services_qos(),
                                                                                error);
    if (!feedback_) return false;
    QosSpec sq;
    sq.reliable = true;
    sq.depth = 1;
    sq.transient_local = true;
    status_ = host->node().template make_writer<action_msgs::msg::dds_::GoalStatusArray_PubSubType>(
        full + "status", sq, error);
    return status_ != nullptr;
  }

  // ---- the owner's side (handler thread) ----
  void executing(const GoalId& id) { set_status(id, kGoalExecuting); }
  void feedback(const GoalId& id, const Feedback& f) {
    if (!feedback_) return;
    FeedbackMessage m;
    std::copy(id.begin(), id.end(), m.goal_id().uuid().begin());
    m.feedback(f);
    feedback_->write(&m);
  }
  /// Ends a goal (kGoalSucceeded, kGoalCanceled or kGoalAborted) with its result.
  void finish(const GoalId& id, std::int8_t status, const Result& result) {
    auto it = goals_.find(id);
    if (it == goals_.end() || goal_terminal(it->second.status)) return;
    it->second.result = result;
    set_status(id, status);
    for (const auto& rid : it->second.waiting) {
      GetResultResponse r;
      r.status(status);
      r.result(result);
      result_->reply(rid, r);
    }
    it->second.waiting.clear();
    ended_.push_back(id);
    while (ended_.size() > kKeptGoals) {
      goals_.erase(ended_.front());
      ended_.pop_front();
    }
  }
  std::int8_t status(const GoalId& id) const {
    auto it = goals_.find(id);
    return it == goals_.end() ? static_cast<std::int8_t>(kGoalUnknown) : it->second.status;
  }
  /// Goals accepted and not ended.
  std::vector<GoalId> active() const {
    std::vector<GoalId> v;
    for (const auto& [id, g] : goals_)
      if (!goal_terminal(g.status)) v.push_back(id);
    return v;
  }
  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t rejected() const { return rejected_; }

 private:
  struct GoalEntry {
    std::int8_t status = kGoalAccepted;
    Stamp stamp;
    Result result;
    std::vector<RequestId> waiting;  // get_result requests
  };

  static Stamp now() {
    return Stamp::from_seconds(
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
  }
  static GoalId id_of(const unique_identifier_msgs::msg::dds_::UUID_& u) {
    GoalId g;
    std::copy(u.uuid().begin(), u.uuid().end(), g.begin());
    return g;
  }

  bool on_send(const SendGoalRequest& rq, SendGoalResponse* out) {
    const GoalId id = id_of(rq.goal_id());
    const Stamp t = now();
    to_wire(t, &out->stamp());
    // A goal id already in use is refused (rcl_action refuses duplicates).
    const bool ok = goals_.find(id) == goals_.end() && (!cb_.on_goal || cb_.on_goal(id, rq.goal()));
    out->accepted(ok);
    if (!ok) {
      ++rejected_;
      return true;
    }
    ++accepted_;
    GoalEntry e;
    e.stamp = t;
    goals_[id] = e;
    publish_status();
    // Start the goal after the answer went out (the client learns it was accepted first).
    const Goal goal = rq.goal();
    host_->post([this, id, goal] {
      if (cb_.on_accepted && !goal_terminal(status(id))) cb_.on_accepted(id, goal);
    });
    return true;
  }

  bool on_cancel(const action_msgs::srv::dds_::CancelGoal_Request_& rq,
                 action_msgs::srv::dds_::CancelGoal_Response_* out) {
    const GoalId id = id_of(rq.goal_info().goal_id());
    const bool all = id == GoalId{};
    std::vector<GoalId> targets;
    bool known = false, terminated = false;
    for (const auto& [gid, g] : goals_) {
      if (!all && gid != id) continue;
      known = true;
      if (goal_terminal(g.status)) terminated = true;
      else targets.push_back(gid);
    }
    std::int8_t code = 0;  // ERROR_NONE
    for (const auto& gid : targets) {
      if (cb_.on_cancel && !cb_.on_cancel(gid)) continue;
      set_status(gid, kGoalCanceling);
      action_msgs::msg::dds_::GoalInfo_ gi;
      std::copy(gid.begin(), gid.end(), gi.goal_id().uuid().begin());
      to_wire(goals_[gid].stamp, &gi.stamp());
      out->goals_canceling().push_back(gi);
    }
    if (out->goals_canceling().empty()) {
      if (!known) code = 2;               // ERROR_UNKNOWN_GOAL_ID
      else if (targets.empty() && terminated) code = 3;  // ERROR_GOAL_TERMINATED
      else code = 1;                      // ERROR_REJECTED
      if (all && !known) code = 0;        // nothing to cancel: not an error
    }
    out->return_code(code);
    return true;
  }

  bool on_get_result(const RequestId& rid, const GetResultRequest& rq, GetResultResponse* out) {
    auto it = goals_.find(id_of(rq.goal_id()));
    if (it == goals_.end()) {
      out->status(kGoalUnknown);
      return true;
    }
    if (goal_terminal(it->second.status)) {
      out->status(it->second.status);
      out->result(it->second.result);
      return true;
    }
    it->second.waiting.push_back(rid);  // answered by finish()
    return false;
  }

  void set_status(const GoalId& id, std::int8_t s) {
    auto it = goals_.find(id);
    if (it == goals_.end() || goal_terminal(it->second.status)) return;
    it->second.status = s;
    publish_status();
  }

  void publish_status() {
    if (!status_) return;
    action_msgs::msg::dds_::GoalStatusArray_ arr;
    for (const auto& [id, g] : goals_) {
      action_msgs::msg::dds_::GoalStatus_ st;
      std::copy(id.begin(), id.end(), st.goal_info().goal_id().uuid().begin());
      to_wire(g.stamp, &st.goal_info().stamp());
      st.status(g.status);
      arr.status_list().push_back(st);
    }
    status_->write(&arr);
  }

  std::string name_;
  Callbacks cb_;
  ServiceHost* host_ = nullptr;
  ServiceServer<typename A::SendGoalRequestPS, typename A::SendGoalResponsePS>* send_ = nullptr;
  ServiceServer<action_msgs::srv::dds_::CancelGoal_Request_PubSubType,
                action_msgs::srv::dds_::CancelGoal_Response_PubSubType>* cancel_ = nullptr;
  ServiceServer<typename A::GetResultRequestPS, typename A::GetResultResponsePS>* result_ = nullptr;
  fdds::DataWriter* feedback_ = nullptr;
  fdds::DataWriter* status_ = nullptr;
  std::map<GoalId, GoalEntry> goals_;
  std::deque<GoalId> ended_;
  std::uint64_t accepted_ = 0, rejected_ = 0;
};

}  // namespace dds
}  // namespace mppi
