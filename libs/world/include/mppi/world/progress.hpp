// mppi/world/progress.hpp - mission completion as a simulator scores it.
//
// Part of the world library (libs/world) the simulators share: completion
// along the straight legs start -> G1 -> ... -> Gn (BOARR): the sum of the
// finished legs plus the projection of the best progress on the current leg,
// over the total length, in percent. Fed with true positions in time order.
#pragma once

#include <array>
#include <vector>

#include "mppi/mission.hpp"

namespace mppi {

class MissionProgress {
 public:
  explicit MissionProgress(const MissionSpec& spec);
  /// A position: a goal counts as reached within mission.goal_tolerance.
  void add(const double* position);
  /// A pose: a goal given with a yaw also needs its heading within mission.yaw_tolerance.
  void add(const Pose& pose);
  double percent() const;
  int goals_reached() const { return reached_; }
  bool all_reached() const { return reached_ == static_cast<int>(legs_.size()); }

 private:
  struct Leg { std::array<double, 3> a, b; double length; bool has_yaw; double yaw; };
  void add(const double* position, const double* yaw);
  std::vector<Leg> legs_;
  double yaw_tolerance_ = 0.25;
  double total_ = 0.0;
  double tolerance_ = 1.0;
  int reached_ = 0;
  double best_on_leg_ = 0.0;
};

}  // namespace mppi
