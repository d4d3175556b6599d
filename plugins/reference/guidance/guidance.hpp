// `guidance` reference provider: a global path through the controller's 3D
// map to the current mission goal, a carrot moving along it for the costs to
// track, and stall detection with recoveries (docs/guidance.md).
//
// Goals are sequenced by goal_sequence's GoalSequence (same parameters: yaw
// mode, landing leg, tolerances). The path is planned by VoxelPlanner (A* or
// Theta* on libs/gridsearch) on a snapshot of InitContext::map. Planning
// runs off the control path's critical part: a plan is spread over control
// cycles, its field built at most `field_cells_per_cycle` cell updates per
// cycle, then its search at most `expansions_per_cycle` node expansions per
// cycle and `max_expansions` per plan; until it is done the previous path (or the goal
// itself) stays the reference, so update() never waits for a whole plan.
// A plan is made for a new goal, when the map changed and the path crosses a
// cell now occupied (at once) or `replan_period` passed since the last one,
// and by the `replan` recoveries.
//
// The Reference: GoalSequence's, with the goal position replaced by the
// carrot (the point `lookahead` metres along the path beyond the vehicle's
// projection on it; the goal itself once nearer), the desired yaw the
// bearing to the carrot (yaw_mode next_goal), and the path as poses
// (Reference::path). On the landing leg the Reference is GoalSequence's.
//
// Progress: the path length left from the vehicle's projection to the goal.
// When it has not fallen by `progress_distance` below its lowest value for
// `stuck_time` seconds (a longer new path raises that mark, without resetting
// the time), the next recovery of `recoveries` runs (climb and back_off for
// `recovery_time`):
//   replan              plan again on the current map;
//   climb               carrot `climb_height` above the vehicle (within the altitude band);
//   back_off            carrot `back_off_distance` back from the vehicle, away from the carrot;
//   replan_unknown_free plan with unknown space free (then kept until the next goal).
// After each of climb and back_off a plan is made too. Progress resets the
// list. When a stall follows the last recovery, the mission is given up
// (mission_failed()). A goal the planner proves unreachable (outside the map,
// inside an obstacle, or enclosed: the search ran out of cells, with unknown
// space free) is given up at once. Counts and plan times are in metrics().
//
// Speed governor: the Reference's speed_limit (the costs' v_max) is lowered
// near obstacles and where the path ahead runs into space not seen yet:
//   v = min(v_max, min_speed + (v_max - min_speed) * d / slow_distance,
//           max(min_speed, sqrt(2 brake_deceleration (s - 0.5 m))))
// with d the distance from the vehicle to the nearest occupied cell of the map
// (slow_distance 0: that part off) and s the length of the path ahead of the
// vehicle that is known free (brake_deceleration 0: that part off).
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "goal_sequence.hpp"
#include "mppi/reference.hpp"
#include "voxel_planner.hpp"

namespace mppi::plugins {

class Guidance final : public ReferenceProvider {
 public:
  enum class Recovery { kReplan = 0, kClimb, kBackOff, kReplanUnknownFree, kCount };
  static const char* recovery_name(Recovery r);

  std::vector<std::string> extension_names() const override;
  const Reference& update(const ReferenceInput& in) override;
  const Reference& current() const override { return ref_; }
  bool set_goal(const Pose& goal, std::string* why) override;
  bool complete() const override { return seq_ && seq_->complete(); }
  bool mission_failed(std::string* why) const override;
  std::vector<Metric> metrics() const override;
  void reset() override;
  void on_maps_ready(const InitContext& ctx) override;

  // For tests and tools.
  const std::vector<std::array<double, 3>>& path() const { return path_; }
  const guidance::VoxelPlanner& planner() const { return planner_; }
  int plans() const { return plans_; }
  bool planning() const { return planning_; }
  int recoveries(Recovery r) const { return rec_count_[static_cast<int>(r)]; }
  int stuck_events() const { return stuck_events_; }
  /// The recovery running now, or -1.
  int active_recovery() const { return active_; }
  const std::string& failure() const { return failure_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void setup();
  void request_plan(guidance::UnknownSpace unknown);
  void start_plan(double now);
  void continue_plan(const std::array<double, 3>& from, double now);
  bool path_blocked_on_map() const;
  void project(const std::array<double, 3>& p);
  void compose(const Reference& seq_ref, const std::array<double, 3>& p);
  void give_up(const std::string& why);
  /// The governor's speed limit at p (see above), at most v_max.
  double governed_speed(const std::array<double, 3>& p, double v_max);
  double obstacle_distance(const std::array<double, 3>& p, double reach) const;
  double known_free_ahead(const std::array<double, 3>& p, double reach) const;
  guidance::VoxelPlannerParams planner_params(guidance::UnknownSpace unknown) const;

  // parameters
  GoalSequenceOptions opt_;
  std::string yaw_mode_ = "next_goal";
  std::string algorithm_ = "astar";
  std::string unknown_space_ = "costly";
  double unknown_cost_ = 0.5, cost_penalty_ = 5.0, clearance_ = 0.5, inflation_radius_ = 2.0;
  double z_min_ = 0.5, z_max_ = -1.0, snap_radius_ = 1.5;
  int max_expansions_ = 300000, expansions_per_cycle_ = 5000, field_cells_per_cycle_ = 400000;
  double lookahead_ = 3.0, replan_period_ = 1.0;
  double stuck_time_ = 6.0, progress_distance_ = 0.5, recovery_time_ = 3.0;
  double climb_height_ = 1.5, back_off_distance_ = 2.0;
  std::vector<std::string> recoveries_{"replan", "climb", "back_off", "replan_unknown_free"};
  int path_capacity_ = 512;
  double min_speed_ = 0.5, slow_distance_ = 0.0, brake_deceleration_ = 1.0;

  // run state
  MissionSpec mission_;
  std::unique_ptr<GoalSequence> seq_;
  const VoxelGrid* map_ = nullptr;
  guidance::VoxelPlanner planner_;
  guidance::UnknownSpace unknown_ = guidance::UnknownSpace::kCostly;  ///< the policy in force
  std::vector<Recovery> sequence_;
  std::vector<std::array<double, 3>> path_, next_;
  std::vector<double> arc_;  ///< cumulative length along path_
  std::vector<Pose> poses_;
  Reference ref_;
  int goal_index_ = -1;
  bool landing_ = false;
  bool planning_ = false, want_plan_ = false, have_path_ = false;
  std::uint64_t planned_version_ = 0;
  double last_plan_time_ = -1e9;
  std::size_t seg_ = 0;
  double s_vehicle_ = 0.0, remaining_ = 0.0;
  // progress and recoveries
  double best_remaining_ = 0.0, last_progress_time_ = 0.0, longest_no_progress_ = 0.0, no_progress_time_ = 0.0;
  int next_recovery_ = 0, active_ = -1;
  double recovery_until_ = 0.0;
  std::array<double, 3> recovery_target_{};
  int stuck_events_ = 0;
  int rec_count_[static_cast<int>(Recovery::kCount)] = {};
  std::string failure_;
  bool failed_ = false;
  // plan statistics
  int plans_ = 0, plans_found_ = 0, budget_exhausted_ = 0, plan_cycles_ = 0, plan_cycles_max_ = 0;
  double plan_ms_ = 0.0, plan_ms_max_ = 0.0, plan_ms_sum_ = 0.0, cycle_ms_max_ = 0.0;
  std::size_t expansions_max_ = 0;
  double governed_time_ = 0.0, speed_limit_min_ = 0.0, speed_limit_sum_ = 0.0;
  std::size_t governed_cycles_ = 0;
  double gov_last_time_ = 0.0;
  std::string why_;
  // carried between cycles
  std::array<double, 3> seq_goal_{};  ///< the current goal's position (GoalSequence's)
  std::array<double, 3> hold_{};      ///< where the vehicle was when the mission was given up
  double yaw_ = 0.0, stall_since_ = 0.0, last_time_ = 0.0;
  std::uint64_t path_version_ = 0;
  bool reset_best_ = false;
  bool searching_ = false;  ///< the field of the plan in progress is ready, its search runs
};

}  // namespace mppi::plugins
