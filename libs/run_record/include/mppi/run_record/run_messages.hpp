// mppi/run_record/run_messages.hpp - a run's iterations as ROS 2 messages.
//
// The channels of a recording and of the live view (docs/observability.md has
// the table): odometry, the command, the goal, the optimal path, the rollout
// subsample as line strips, TF (world -> base_link), /clock (simulated time),
// /diagnostics (1 Hz), the map as a point cloud of occupied voxel centres, and
// mppi_msgs/msg/Iteration (stage times, ESS, lambda, costs). Messages are CDR
// (ros2msg.hpp); conversions from state vectors come from the dynamics plugin.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mppi/run_observer.hpp"
#include "mppi/run_record/ros2msg.hpp"

namespace mppi::run_record {

struct ChannelDef {
  std::string topic;
  std::string type;       ///< "nav_msgs/msg/Odometry"
  std::string schema;     ///< ros2msg text with dependencies
  bool latched = false;   ///< transient local (the map)
  /// rosbag2's offered_qos_profiles (YAML) for the channel's metadata.
  std::string qos_yaml() const;
};

class RunMessages {
 public:
  /// One encoded message: channel index into channels(), log time [ns], CDR bytes.
  using Sink = std::function<void(std::size_t channel, std::uint64_t time_ns, const std::string& cdr)>;

  /// Chooses the channels for this run (the command's type from the dynamics).
  /// Throws std::runtime_error when a definition is missing.
  void start(const RunInfo& info);
  const std::vector<ChannelDef>& channels() const { return channels_; }

  /// The messages of one iteration.
  void iteration(const RunObservation& o, const Sink& sink);
  /// The map (world at start, snapshots) as a point cloud; `elapsed` since the start.
  void map(const VoxelGrid& g, double elapsed, const Sink& sink);
  /// The time of the latest iteration [ns] (0 before the first).
  std::uint64_t last_time_ns() const { return last_ns_; }
  /// Transport clock minus elapsed of the latest iteration [s].
  double clock_offset() const { return offset_; }
  bool simulated() const { return simulated_; }

 private:
  std::size_t add(const std::string& topic, const std::string& type, bool latched = false);
  const Dynamics* dyn_ = nullptr;
  RunInfo info_;
  bool simulated_ = true;
  std::vector<ChannelDef> channels_;
  std::size_t odom_ = 0, tf_ = 0, clock_ = 0, goal_ = 0, path_ = 0, rollouts_ = 0, iter_ = 0, diag_ = 0,
              map_ = 0, command_ = 0;
  enum class Command { kNone, kActuators, kWrench } command_type_ = Command::kNone;
  std::uint64_t last_ns_ = 0;
  double offset_ = 0.0;
  double last_diag_ = -1e9;
  bool have_goal_ = false;
  Pose last_goal_;
  std::size_t last_rollouts_ = 0;
  Cdr cdr_;
};

/// Seconds -> ns (negative times are 0).
std::uint64_t to_ns(double seconds);

}  // namespace mppi::run_record
