// mppi/dds/ros2_follow_path.hpp - Nav2's controller interface: the
// `follow_path` action (nav2_msgs/action/FollowPath, Jazzy form) on the
// generic action server (action_server.hpp).
//
// A goal is rejected while the node may not command (lifecycle not active).
// An accepted goal first ends every other active goal (preemption: aborted,
// error_code NONE, "preempted by a new goal"), then its path is checked: empty,
// a non-finite pose, an invalid stamp or decreasing stamps end it at once with
// INVALID_PATH (103). A path (or a pose) in another frame than the
// controller's is brought into it through the node's TF buffer
// (poses_in_frame()); when no transform is available (an unknown frame,
// frames not connected, a transform older than the buffer's tolerance, no
// buffer) the goal ends with TF_ERROR (102). error_msg says why in one line.
// A valid path goes to the controller's reference (hand_path) and the goal
// executes: every `feedback_period` s feedback with
// the straight-line distance from the robot to the path's last pose and the
// robot's speed; the goal SUCCEEDS (NONE) within `goal_tolerance` of the last
// pose (xy), is ABORTED with FAILED_TO_MAKE_PROGRESS (105) when the robot
// moved less than `progress_radius` in `progress_time` (Nav2's
// SimpleProgressChecker), with CONTROLLER_TIMED_OUT (107) after `timeout` s
// (0: none), and is CANCELED on request. Everything runs on the ServiceHost's
// thread; update_pose() may come from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "mppi/dds/action_server.hpp"
#include "mppi/tf/tf_buffer.hpp"
#include "mppi/types.hpp"
#include "nav2_msgs/action/FollowPathPubSubTypes.h"

namespace mppi {
namespace dds {

struct FollowPathTypes {
  using SendGoalRequestPS = nav2_msgs::action::dds_::FollowPath_SendGoal_Request_PubSubType;
  using SendGoalResponsePS = nav2_msgs::action::dds_::FollowPath_SendGoal_Response_PubSubType;
  using GetResultRequestPS = nav2_msgs::action::dds_::FollowPath_GetResult_Request_PubSubType;
  using GetResultResponsePS = nav2_msgs::action::dds_::FollowPath_GetResult_Response_PubSubType;
  using FeedbackMessagePS = nav2_msgs::action::dds_::FollowPath_FeedbackMessage_PubSubType;
};

/// nav2_msgs/action/FollowPath result codes.
enum FollowPathError : std::uint16_t {
  kFollowPathNone = 0, kFollowPathUnknown = 100, kFollowPathInvalidController = 101, kFollowPathTfError = 102,
  kFollowPathInvalidPath = 103, kFollowPathPatienceExceeded = 104, kFollowPathNoProgress = 105,
  kFollowPathNoValidControl = 106, kFollowPathTimedOut = 107,
};

/// The poses of `path` in frame `target`: each pose from its own frame (its
/// header.frame_id, else the path's) through `tf` (null: no TF, so only poses
/// already in `target` pass), looked up at the pose's stamp, else the path's
/// stamp, 0 meaning the latest time the buffer has for the chain; a dynamic
/// transform may be at most the buffer's tolerance
/// (tf::TfBufferOptions::tolerance) older than that time. Positions and
/// orientations are transformed (a zero quaternion is no rotation). The poses
/// must be checked first (finite numbers, valid stamps). False + one line
/// naming both frames when a transform is not available.
bool poses_in_frame(const nav_msgs::msg::dds_::Path_& path, const std::string& target, const tf::TfBuffer* tf,
                    std::vector<Pose>* out, std::string* why);

/// Checks a goal path and brings it into frame_id (empty: any frame, kept as
/// it is) through tf (may be null); false + code (INVALID_PATH, TF_ERROR) and
/// one line.
bool follow_path_check(const nav_msgs::msg::dds_::Path_& path, const std::string& frame_id, std::vector<Pose>* out,
                       std::uint16_t* code, std::string* why, const tf::TfBuffer* tf = nullptr);

class FollowPathServer {
 public:
  struct Options {
    std::string name = "follow_path";
    std::string frame_id;          ///< the controller's frame; empty: any
    /// The node's TF buffer (fed from /tf and /tf_static; must outlive the
    /// server), through which paths in other frames are transformed; null:
    /// a path must be in frame_id.
    const tf::TfBuffer* tf = nullptr;
    double goal_tolerance = 0.25;  ///< m (xy)
    double progress_radius = 0.5;  ///< m
    double progress_time = 10.0;   ///< s
    double timeout = 0.0;          ///< s, 0 = none
    double feedback_period = 0.1;  ///< s
  };
  /// may_command: whether a goal may be accepted now; hand_path: the path for
  /// the controller's reference; both called on the handler thread.
  FollowPathServer(Options o, std::function<bool()> may_command,
                   std::function<void(const std::vector<Pose>&)> hand_path);

  bool attach(ServiceHost* host, std::string* error);
  /// The robot's position at time t [s, any clock that does not jump] (any thread).
  void update_pose(double t, const std::array<double, 3>& position);
  /// A goal is executing (any thread).
  bool executing() const { return executing_.load(); }
  /// Ends the executing goal (handler thread), e.g. on deactivation.
  void abort_all(std::uint16_t code, const std::string& why);

  std::uint64_t goals_accepted() const { return server_.accepted(); }
  std::uint64_t goals_rejected() const { return server_.rejected(); }
  std::uint64_t goals_invalid() const { return invalid_.load(); }
  std::uint64_t goals_succeeded() const { return succeeded_.load(); }

 private:
  using Server = ActionServer<FollowPathTypes>;
  void accepted(const GoalId& id, const Server::Goal& goal);
  void tick();
  void end(std::int8_t status, std::uint16_t code, const std::string& why);

  Options o_;
  std::function<bool()> may_command_;
  std::function<void(const std::vector<Pose>&)> hand_path_;
  Server server_;
  // the executing goal (handler thread)
  bool have_goal_ = false;
  GoalId goal_{};
  std::vector<Pose> path_;
  double started_ = 0, anchor_t_ = 0, last_t_ = -1;
  std::array<double, 3> anchor_{}, last_{};
  bool have_anchor_ = false;
  std::atomic<bool> executing_{false};
  std::atomic<std::uint64_t> invalid_{0}, succeeded_{0};
  // the newest pose (any thread)
  std::mutex pose_mutex_;
  bool have_pose_ = false;
  double pose_t_ = 0;
  std::array<double, 3> pose_{};
};

}  // namespace dds
}  // namespace mppi
