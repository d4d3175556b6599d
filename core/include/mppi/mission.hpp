// mppi/mission.hpp - the mission: start, goals, tolerance, speed limit, landing.
//
// Read by the core from the YAML `mission:` section. The executive switches
// goals (on the estimated state) and hands each cycle's Reference to the
// costs; simulators score the true trajectory with MissionProgress.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mppi/types.hpp"

namespace mppi {

struct MissionSpec {
  std::array<double, 3> start_position{0, 0, 0};
  double start_yaw = 0.0;
  std::vector<std::array<double, 3>> goals;  ///< in order
  double goal_tolerance = 1.0;               ///< [m], BOARR: 1 m
  double max_speed = 1.5;                    ///< v_max [m/s]
  bool land = true;                          ///< descend at the last goal after reaching it
  double landing_height = 0.0;               ///< ground level for landing [m]
  double landed_tolerance = 0.15;            ///< |z - landing_height| to count as landed [m]
  double landed_speed = 0.3;                 ///< and |v| below this to count as landed [m/s]
  /// Desired yaw: "next_goal" (bearing from the vehicle to the current goal,
  /// the paper's "pointing to the next goal") or "fixed" (start_yaw).
  std::string yaw_mode = "next_goal";
  double timeout = 400.0;                    ///< give up after this much mission time [s]
  /// Integral action on the reference (0 = off, the paper): each update (control cycle) adds
  /// this fraction of the position error (goal - position) to an offset, clamped to
  /// +-reference_integral_limit per axis, and the reference is goal + offset. Removes the steady
  /// offset an unmodelled constant force (wind, mass error) leaves; kept across goals.
  double reference_integral = 0.0;
  double reference_integral_limit = 2.0;     ///< [m]
};

/// Goal sequencing; no allocation after construction.
class MissionTracker {
 public:
  explicit MissionTracker(const MissionSpec& spec);
  /// Advance on the current position (and world-frame velocity, if known:
  /// landing completes only when slow; null skips that check); returns the
  /// reference to track.
  const Reference& update(const double* position, const double* velocity = nullptr);
  bool landing() const { return landing_; }
  /// A goal from outside (e.g. a ROS goal topic) replaces the current goal;
  /// the goals after it stay. Resumes a completed or landing mission.
  void override_goal(const std::array<double, 3>& goal);
  const Reference& reference() const { return ref_; }
  bool complete() const { return complete_; }
  int goal_index() const { return index_; }
  int goal_count() const { return static_cast<int>(spec_.goals.size()); }

 private:
  void set_goal(int i, const double* position);
  void update_yaw(const double* position);
  void integrate(const double* position);
  MissionSpec spec_;
  Reference ref_;
  int index_ = 0;
  bool landing_ = false;
  bool complete_ = false;
  std::array<double, 3> offset_{0.0, 0.0, 0.0};  ///< integral action (reference_integral)
};

/// Completion along the straight legs start->G1->...->Gn (BOARR): the sum of
/// the finished legs plus the projection of the best progress on the current
/// leg, over the total length, in percent. Feed true positions in time order.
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
