// mppi/mission.hpp - the mission description (YAML `mission:`).
//
// Vehicle-agnostic data read by the core and handed to plugins through
// InitContext::mission: where the run starts, the goal poses in order, the
// tolerance that counts a goal as reached, the speed limit and the time
// allowed. What a vehicle does with it (goal switching, a final leg, a heading
// rule) belongs to the reference provider (mppi/reference.hpp); how a
// simulator scores it belongs to the simulator.
#pragma once

#include <array>
#include <vector>

#include "mppi/types.hpp"

namespace mppi {

struct MissionGoal {
  std::array<double, 3> position{0, 0, 0};  ///< world frame [m] (z = 0 for planar goals)
  bool has_yaw = false;                     ///< a heading is part of the goal
  double yaw = 0.0;                         ///< [rad], when has_yaw
  Pose pose() const { return Pose::from_yaw(position, yaw); }
};

struct MissionSpec {
  std::array<double, 3> start_position{0, 0, 0};
  double start_yaw = 0.0;
  /// In order. YAML rows: [x, y] (planar, z = 0), [x, y, z] or [x, y, z, yaw].
  std::vector<MissionGoal> goals;
  double goal_tolerance = 1.0;   ///< [m], distance that counts a goal as reached
  double yaw_tolerance = 0.25;   ///< [rad], heading error that counts a goal with a yaw as reached
  double max_speed = 1.5;        ///< speed limit [m/s] (Reference::speed_limit)
  double timeout = 400.0;        ///< give up after this much mission time [s]
  Pose start_pose() const { return Pose::from_yaw(start_position, start_yaw); }
};

}  // namespace mppi
