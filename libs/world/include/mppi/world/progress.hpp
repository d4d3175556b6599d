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
  void add(const double* position);
  double percent() const;
  int goals_reached() const { return reached_; }
  bool all_reached() const { return reached_ == static_cast<int>(legs_.size()); }

 private:
  struct Leg { std::array<double, 3> a, b; double length; };
  std::vector<Leg> legs_;
  double total_ = 0.0;
  double tolerance_ = 1.0;
  int reached_ = 0;
  double best_on_leg_ = 0.0;
};

}  // namespace mppi
