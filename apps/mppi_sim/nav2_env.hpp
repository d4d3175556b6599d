// nav2_env.hpp - mppi_sim as the Nav2 side of a ground robot (`--nav2`):
// what a Nav2 system around the controller would publish, over DDS.
//
//  * TF: map -> odom on /tf_static (reliable, transient local; the pose of
//    odom in map, `--map-odom x,y,yaw`), odom -> base_link on /tf each step
//    (reliable, volatile, depth 100), stamped with the step's time;
//  * odometry in the odom frame: the simulator's estimate (in its world
//    frame, which is map) is moved into odom before it goes out on `odom`;
//  * the costmap (`--nav2-map YAML`, a map_server map): through libs/costmap2d
//    (Nav2's static layer rules, then inflation) as nav2_msgs/Costmap on
//    /local_costmap/costmap_raw and as nav_msgs/OccupancyGrid (Nav2's cost
//    translation) on /local_costmap/costmap, both reliable, transient local,
//    keep last 1, in the map frame, published once;
//  * the path: the global planner's part (A* of libs/costmap2d on the
//    inflated map, from the mission's start to its first goal, or a straight
//    line without a map) as nav_msgs/Path on `plan` in the map frame, sent
//    once the controller's reader has matched.
// The controller's commands come on cmd_vel as TwistStamped (lock-step needs
// the stamp; SimulatorLockstep::Options::twist).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/dds/participant.hpp"
#include "mppi/mission.hpp"
#include "mppi/types.hpp"

namespace mppi {
namespace apps {

struct Nav2EnvOptions {
  std::string map_frame = "map", odom_frame = "odom", base_frame = "base_link";
  std::array<double, 3> map_to_odom{0, 0, 0};  ///< odom's pose in map: x [m], y [m], yaw [rad]
  std::string map_yaml;                        ///< map_server map ("" : no costmap)
  double inflation_radius = 0.55, cost_scaling_factor = 10.0, inscribed_radius = 0.0;  ///< Nav2's inflation layer
  std::string plan_topic = "plan";             ///< "" : no path
  double match_timeout = 30.0;                 ///< wall seconds to wait for the controller's /tf_static and path readers
};

class Nav2Env {
 public:
  ~Nav2Env();
  /// Writers on `node` (which must outlive this object), the costmap loaded
  /// and published, the path planned. False + one line.
  bool attach(mppi::dds::Node& node, const Nav2EnvOptions& options, const MissionSpec* mission, std::string* error);
  /// Each step, before its odometry goes out: *estimate (world = map frame)
  /// is moved into the odom frame; odom -> base_link goes out on /tf; the
  /// path goes out once the controller listens.
  void on_step(double t, OdometryData* estimate);
  std::size_t path_poses() const { return path_.size(); }

 private:
  void publish_costmap();
  void publish_path(double t);
  /// Waits (match_timeout at most) until `w` has matched a reader.
  void wait_matched(eprosima::fastdds::dds::DataWriter* w) const;

  Nav2EnvOptions o_;
  mppi::dds::Node* node_ = nullptr;
  eprosima::fastdds::dds::DataWriter *tf_ = nullptr, *tf_static_ = nullptr, *costmap_ = nullptr, *grid_ = nullptr,
                                     *plan_ = nullptr;
  costmap2d::Costmap2D inflated_;
  bool have_map_ = false, path_sent_ = false, static_matched_ = false;
  std::vector<std::array<double, 3>> path_;  // x, y, yaw in map
};

}  // namespace apps
}  // namespace mppi
