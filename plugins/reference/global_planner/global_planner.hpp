// `global_planner` reference provider: a grid path from the vehicle to the
// goal on the inflated costmap of the pipeline's map (docs/ground.md, "Global
// planner").
//
// Goals: the mission's, in order (the next one once the vehicle is within
// mission.goal_tolerance, and within mission.yaw_tolerance of a goal given with
// a heading), or one received from outside (set_goal()), which replaces them.
// The costmap: the pipeline's map (InitContext map, one layer: occupied ->
// LETHAL_OBSTACLE, unknown -> NO_INFORMATION) inflated with inflation_radius,
// cost_scaling_factor and inscribed_radius (libs/costmap2d). Planning: A* or
// Theta* (libs/costmap2d's GridPlanner: `algorithm`, `cost_penalty`,
// `lethal_cost`, `unknown_space`, `unknown_cost`), or, for a car-like robot,
// Hybrid-A* (`hybrid_astar`, hybrid_astar.hpp: arcs of `min_turning_radius`,
// backwards too with `allow_reverse`; the path's poses carry the heading and
// the direction of travel), synchronously inside update(), at most
// `max_expansions` node expansions per plan (deterministic: no threads). With
// `enforce_path_inversion` the Reference holds the path only up to its next
// cusp, and the rest once the vehicle is within `inversion_xy_tolerance` and
// `inversion_yaw_tolerance` of that cusp (Nav2's path handler). A plan is made for a new goal, when the map changed
// (VoxelGrid::version(); the changed rows are found against this provider's
// copy and re-inflated incrementally), when the vehicle has not come
// `stall_distance` closer to the goal for `stall_time`, and every
// `replan_period` (0: never). A start inside an obstacle's inscribed zone plans
// from the nearest free cell within `start_search_radius`.
//
// The Reference: the goal pose (goal_orientation for a goal with a heading),
// the path (start, the cells' centres, the goal; at most `path_capacity`
// poses, evenly thinned), path_version bumped with every new path; extension
// values vehicle_x, vehicle_y, vehicle_yaw, path_index (the path pose nearest
// to the vehicle). A goal that cannot be reached (the planner searched every
// cell it may enter, or the goal is in an obstacle, or off the map) is
// reported with one line on the log; the Reference then holds the vehicle's
// pose at that moment (goal and a one-pose path) and complete() is true with
// failed() and status() saying why, so the run does not drive into a wall;
// mission_failed() then ends the run with that reason (status mission_failed). A
// plan that runs out of its expansion budget keeps the previous path (or holds
// the pose) and is tried again at the next trigger.
// Buffers (costmap, planner, path) are sized at init; update() allocates only
// on the failure paths (the one log line).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/costmap2d/inflation.hpp"
#include "mppi/costmap2d/occupancy.hpp"
#include "mppi/costmap2d/planner.hpp"
#include "mppi/mission.hpp"
#include "mppi/reference.hpp"
#include "hybrid_astar.hpp"

namespace mppi::plugins {

class GlobalPlanner final : public ReferenceProvider {
 public:
  enum Extension { kVehicleX = 0, kVehicleY, kVehicleYaw, kPathIndex, kExtensionCount };
  std::vector<std::string> extension_names() const override {
    return {"vehicle_x", "vehicle_y", "vehicle_yaw", "path_index"};
  }
  const Reference& update(const ReferenceInput& in) override;
  const Reference& current() const override { return ref_; }
  bool set_goal(const Pose& goal, std::string* why) override;
  bool complete() const override { return complete_; }
  /// An unreachable goal ends the run (status mission_failed) with status() as the reason.
  bool mission_failed(std::string* why) const override {
    if (!failed_) return false;
    if (why) *why = status_;
    return true;
  }
  void reset() override;
  void on_maps_ready(const InitContext& ctx) override;

  /// True once a goal was found unreachable (complete() is then true too).
  bool failed() const { return failed_; }
  /// One line: "planning", "following the path to goal i of n", "mission complete", or why it failed.
  const std::string& status() const { return status_; }
  /// Plans made so far (each new path, replans included).
  int plans() const { return plans_; }
  /// The whole last path (every segment), and the direction of travel of each pose (+1, -1).
  const std::vector<Pose>& full_path() const { return path_; }
  const std::vector<int>& directions() const { return direction_; }
  /// Segments of the last path (split at its cusps) and the one published now.
  int segment_count() const { return static_cast<int>(segment_end_.size()); }
  int segment() const { return segment_; }
  const costmap2d::Costmap2D& costmap() const { return inflated_; }
  const costmap2d::GridPlanner& planner() const { return planner_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  struct Goal {
    Pose pose;
    bool has_yaw = false;
  };
  void refresh_map();
  bool plan_from(double x, double y, double yaw);
  void setup_from_map();  ///< sizes the costmaps and the planner on the filled map
  void hold(double x, double y, double yaw);
  void publish_goal();
  bool find_start(int* ix, int* iy) const;
  void set_status_following();
  void publish_segment(int s);
  bool plan_hybrid(double sx, double sy, double yaw, const Goal& g);

  // parameters
  std::string algorithm_ = "astar";
  double cost_penalty_ = 3.0;
  int lethal_cost_ = 253;
  std::string unknown_space_ = "forbidden";
  int unknown_cost_ = 200;
  int max_expansions_ = 200000;
  double inflation_radius_ = 0.55;
  double cost_scaling_factor_ = 10.0;
  double inscribed_radius_ = 0.0;
  double stall_time_ = 5.0;
  double stall_distance_ = 0.2;
  double replan_period_ = 0.0;
  bool replan_on_map_change_ = true;
  int path_capacity_ = 1024;
  double start_search_radius_ = 0.5;
  double goal_tolerance_ = 0.0;
  double min_turning_radius_ = 0.4;
  bool allow_reverse_ = true;
  int heading_bins_ = 72;
  double reverse_penalty_ = 2.0;
  double change_penalty_ = 1.0;
  double non_straight_penalty_ = 1.05;
  double search_xy_tolerance_ = 0.15;
  double search_yaw_tolerance_ = 0.15;
  bool enforce_path_inversion_ = false;
  double inversion_xy_tolerance_ = 0.2;
  double inversion_yaw_tolerance_ = 0.4;

  // run state
  MissionSpec mission_;
  std::vector<Goal> goals_;  ///< capacity reserved at init (mission goals, or one external goal)
  int goal_ = 0;
  double tolerance_ = 0.5, yaw_tolerance_ = 0.25;
  const VoxelGrid* map_ = nullptr;
  costmap2d::OccupancyMirror mirror_;  ///< this provider's copy of the occupancy layer
  costmap2d::Costmap2D base_, inflated_;
  costmap2d::InflationLayer inflation_;
  costmap2d::GridPlanner planner_;
  HybridAStar hybrid_;
  std::vector<HybridPose> hybrid_path_;  ///< the hybrid planner's path
  std::vector<int> direction_;           ///< per pose of path_: +1 forwards, -1 backwards
  std::vector<int> segment_end_;         ///< last pose of each segment of path_ (a cusp, or the goal)
  int segment_ = 0;                      ///< the segment published (enforce_path_inversion)
  std::vector<costmap2d::Pose2> raw_;  ///< the planner's path (capacity: every cell)
  std::vector<Pose> path_;             ///< what the Reference points to (capacity path_capacity)
  Reference ref_;
  bool complete_ = false, failed_ = false, need_plan_ = true, have_path_ = false;
  double best_distance_ = 0.0, best_time_ = 0.0, last_plan_time_ = 0.0;
  int plans_ = 0;
  std::string status_;
  std::string why_;  ///< scratch for the planner's reason (capacity reserved)
};

}  // namespace mppi::plugins
