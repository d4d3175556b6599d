// nav2_io.hpp - the `dds` transport's Nav2 controller interface (a ground
// robot): cmd_vel as geometry_msgs/Twist or TwistStamped, TF (/tf,
// /tf_static) to resolve the robot pose in the controller's frame, a path
// input (nav_msgs/Path, e.g. Nav2's `plan`), `speed_limit`
// (nav2_msgs/SpeedLimit), the footprint (geometry_msgs/PolygonStamped) and the
// transformed plan out. Owned by DdsTransport; docs/dds.md, "Nav2".
//
// Frames: the controller works in `global_frame` (Nav2's local costmap
// global_frame, "odom" by default). The odometry message gives base_link in
// its header frame (odom); TF gives that frame in global_frame (map -> odom),
// looked up at the odometry's stamp within `transform_tolerance`. A
// transform that is missing or older than that drops the state (counted,
// one rate-limited line naming the transform): the controller gets no fresh
// state and the executive's state timeout stops commanding (failsafe).
//
// Threads: the listeners (Fast DDS) fill the TF buffer, the path slot and
// the limits; the control thread takes the path (poll_path); the transport's
// I/O thread writes the command (write_command).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "mppi/dds/latest_slot.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/dds/ros2_follow_path.hpp"
#include "mppi/dds/twist.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/parameters.hpp"
#include "mppi/tf/tf_buffer.hpp"
#include "mppi/types.hpp"

#include "geometry_msgs/msg/PolygonStamped.h"
#include "nav_msgs/msg/Path.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace mppi {
namespace dds {

/// A received path in `global_frame`: refused (false + one line) when empty,
/// longer than max_poses, with a bad stamp, a NaN or infinite pose, pose
/// stamps that go back, or a pose whose frame (its own, else the path's) TF
/// (null: none) cannot bring into global_frame at its stamp (else the path's;
/// 0: the latest time), within the buffer's tolerance. Positions and
/// orientations are transformed (poses_in_frame(), ros2_follow_path.hpp,
/// which a FollowPath goal's path goes through too). A zero quaternion is
/// taken as no rotation.
bool path_in_frame(const nav_msgs::msg::dds_::Path_& path, const tf::TfBuffer* tf, const std::string& global_frame,
                   std::size_t max_poses, std::vector<Pose>* out, std::string* why);

class Nav2Io {
 public:
  Nav2Io();
  ~Nav2Io();
  /// "twist" or "twist_stamped": cmd_vel as a velocity command.
  static bool is_twist(const std::string& command_type) {
    return command_type == "twist" || command_type == "twist_stamped";
  }

  void declare_parameters(ParameterDeclarer& p);
  bool validate(std::string* error) const;

  /// Readers and writers on `node` (which must outlive them, see detach()).
  /// With a twist command_type the command writer on `command_topic`
  /// (the dynamics' controls must have a twist form). Throws PluginError.
  using Warn = std::function<void(const std::atomic<std::uint64_t>* counter, const std::string& line)>;
  void attach(Node& node, const Dynamics& dyn, const std::string& command_type, const std::string& command_topic,
              const QosSpec& command_qos, Warn warn);
  void detach();

  /// The command writer (null without a twist command_type).
  fdds::DataWriter* command_writer() const { return command_writer_; }
  /// I/O thread: u as a twist, each component within speed_limit of the
  /// dynamics' bounds. False when the write failed.
  bool write_command(const float* u, double stamp_s);

  /// Listener thread: the odometry's pose (base_link in od->frame_id) in
  /// global_frame; od->frame_id becomes global_frame. True without tf or
  /// when the frames are the same. False + the reason, counted.
  bool resolve_pose(OdometryData* od, std::string* why);
  bool tf_enabled() const { return tf_; }
  const std::string& global_frame() const { return global_frame_; }
  const tf::TfBuffer& tf_buffer() const { return *buffer_; }
  tf::TfBuffer& tf_buffer() { return *buffer_; }

  /// Control thread: a new path (in global_frame) since the last call.
  bool poll_path(std::vector<Pose>* path);

  /// Current speed-limit factor in (0, 1] (1: none).
  double speed_limit_ratio() const { return ratio_.load(); }
  /// The same limit in m/s (the factor times the dynamics' vx bound; 0:
  /// none), for the optimizer (Transport::speed_limit()). Any thread.
  double speed_limit_mps() const { return limit_mps_.load(); }

  std::vector<Metric> metrics() const;
  /// The reason the last pose could not be resolved ("" when the last one was).
  std::string tf_status() const;

  // ---- inputs (the listeners; public for tests) ----
  void on_tf(const tf2_msgs::msg::dds_::TFMessage_& m, bool is_static);
  void on_path(const nav_msgs::msg::dds_::Path_& m);
  void on_speed_limit(bool percentage, double limit, std::uint32_t nanosec);
  void on_footprint(const geometry_msgs::msg::dds_::PolygonStamped_& m);

 private:
  struct Listeners;
  struct PathBuf {
    std::vector<Pose> poses;
  };
  void warn(const std::atomic<std::uint64_t>* c, const std::string& line) const {
    if (warn_) warn_(c, line);
  }

  // parameters
  bool tf_ = false;
  std::string global_frame_ = "odom";
  std::string tf_topic_ = "/tf", tf_static_topic_ = "/tf_static";
  double transform_tolerance_ = 0.1, tf_cache_time_ = 10.0;
  std::string path_topic_, speed_limit_topic_, footprint_topic_, transformed_plan_topic_;
  int max_path_poses_ = 100000;

  // context
  Node* node_ = nullptr;
  std::unique_ptr<tf::TfBuffer> buffer_;
  std::unique_ptr<Listeners> listeners_;
  std::vector<fdds::DataReader*> readers_;
  fdds::DataWriter* command_writer_ = nullptr;
  fdds::DataWriter* plan_writer_ = nullptr;
  bool stamped_ = false;
  TwistLayout layout_;
  std::vector<float> lo_, hi_;
  std::string frame_of_base_ = "base_link";
  Warn warn_;

  LatestSlot<PathBuf> path_slot_;
  std::atomic<double> ratio_{1.0};
  std::atomic<double> limit_mps_{0.0};
  std::atomic<double> footprint_radius_{0.0};
  mutable std::mutex status_mu_;
  std::string tf_status_;

  std::atomic<std::uint64_t> tf_received_{0}, tf_refused_{0}, pose_unresolved_{0}, paths_received_{0},
      paths_refused_{0}, limits_received_{0}, limits_refused_{0}, footprints_received_{0}, footprints_refused_{0},
      commands_limited_{0};
};

}  // namespace dds
}  // namespace mppi
