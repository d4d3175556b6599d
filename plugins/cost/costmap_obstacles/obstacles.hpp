// `obstacles` cost: Nav2 MPPI's ObstaclesCritic on a costmap, for ground
// robots (docs/ground_critics.md, "obstacles").
//
// The costmap. Built at init from
//  * the pipeline's map (InitContext::map, the core's occupancy VoxelGrid with
//    nz == 1): occupied -> LETHAL_OBSTACLE, unknown per track_unknown_space;
//  * and/or a map_server map (`map_file`, a YAML in any of its modes, through
//    Nav2's static-layer rules, or `map_values: cost`: a raw-mode image whose
//    pixel values are the costmap values themselves, graded costs included);
// both given: the larger value per cell (one geometry). The result is
// inflated (libs/costmap2d's InflationLayer: inflation_radius,
// cost_scaling_factor, inscribed_radius). Changes of the pipeline's map are
// followed: when VoxelGrid::version() moved, the cells that differ from this
// cost's copy of the occupancy layer are found row by row (whoever cleared
// the grid's change list), written into the base costmap, and only the
// windows they touch are re-inflated. This runs in set_reference(), so a
// change made by the cycle's map update is seen from the next cycle on.
//
// Scoring (Nav2's ObstaclesCritic, per rollout over x_1..x_T): the cell under
// each pose (or, with consider_footprint, the footprint's cost where the point
// cost reaches the circumscribed cost); free cells score nothing; a collision
// (LETHAL_OBSTACLE or any value >= lethal_threshold; INSCRIBED without a
// footprint; NO_INFORMATION, also off the map, unless track_unknown_space)
// ends the walk and the rollout scores critical_weight * collision_cost;
// otherwise the distance to the obstacle read back from the value,
//   d = (s r_in - ln(c) + ln(253)) / s   (- r_in for a point cost),
// adds critical_weight (collision_margin_distance - d) where d < margin,
// repulsion_weight (inflation_radius - d) / T away from the goal, and
// trajectory_weight (inflation_radius - d) where d < inflation_radius (the
// MPPI comparison task's obstacle term). Score = A^cost_power, A the sum.
// Per step as the ground critics: the steps of a rollout sum to its score
// (step term a_t times A^(p-1)); a colliding rollout has its whole score at
// the colliding step. Nav2 also subtracts the batch's least repulsion (a
// shift common to every rollout: no effect on the weights for cost_power 1);
// that needs the whole batch and is not done here.
//
// The CUDA half (obstacles_cuda.cu) keeps the inflated costmap on the device.
// The costmap is large and rarely changes, so it is not part of the refresh
// block (which the core copies whole before every replay): prepare()
// allocates the device copy and a pinned staging mirror and uploads it once;
// before_replay(stream) copies the rows of the windows changed since the last
// replay into the staging mirror and enqueues cudaMemcpyAsync of those rows
// on `stream`, the stream the core launches the graph on right after
// before_replay(), so the copies precede every kernel of that replay (stream
// order) and the mirror is not rewritten before they complete (the core
// synchronises the stream at the end of every iterate()). Nothing is copied
// while the map does not change. The per-cycle values (ObstacleParams: goal,
// tables, footprint) travel in the part's refresh slice.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/costmap2d/footprint.hpp"
#include "mppi/costmap2d/inflation.hpp"
#include "mppi/costmap2d/occupancy.hpp"
#include "obstacles_math.hpp"

namespace mppi::plugins {

class ObstaclesCost : public Cost {
 public:
  ObstaclesCost() = default;
  void set_reference(const Reference& ref) override;
  void running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                    int stride) const override;

  static constexpr int kChunk = 64;

  /// The inflated costmap the rollouts are scored on.
  const costmap2d::Costmap2D& costmap() const { return inflated_; }
  /// The costmap before inflation (static map and pipeline map combined).
  const costmap2d::Costmap2D& base_costmap() const { return base_; }
  const obstacles::ObstacleParams& params() const { return P_; }
  /// Brings the costmap up to date with the pipeline's map now (set_reference() does it every cycle).
  void refresh_map();
  /// Rebuilds the costmap from scratch (tests compare it with the incremental path).
  void rebuild_costmap();
  /// Windows of the inflated costmap changed since the device half last
  /// uploaded (cleared by it; the CPU path ignores them).
  costmap2d::Costmap2D& mutable_costmap() { return inflated_; }
  double circumscribed_radius() const { return circumscribed_; }
  double inscribed_radius() const { return inscribed_; }

#ifdef MPPI_PLUGIN_HAS_CUDA
  CostCuda* cuda() override;  // obstacles_cuda.cu
#endif

 protected:
  /// The plugin's name in messages.
  const char* name() const { return cost_critic_ ? "cost_critic" : "obstacles"; }
  /// `cost_critic`: Nav2's CostCritic instead of the ObstaclesCritic (CostCriticCost).
  explicit ObstaclesCost(bool cost_critic) : cost_critic_(cost_critic) {}
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;
  bool on_parameter_changed(const std::string& name, std::string* error) override;

 private:
  void build_tables();
  void rebuild_params();
  bool occupancy_geometry_matches(const VoxelGrid& g) const;
  std::uint8_t combine(std::size_t i) const;

  const bool cost_critic_ = false;
  // parameters (Nav2's names)
  double cost_weight_ = 3.81;
  double critical_cost_ = 300.0;
  double near_collision_cost_ = 253.0;
  int trajectory_point_step_ = 2;
  bool consider_footprint_ = false;
  int cost_power_ = 1;
  double repulsion_weight_ = 1.5;
  double critical_weight_ = 20.0;
  double collision_cost_ = 100000.0;
  double collision_margin_distance_ = 0.10;
  double near_goal_distance_ = 0.5;
  double trajectory_weight_ = 0.0;
  int lethal_threshold_ = 254;
  bool track_unknown_space_ = false;
  double inflation_radius_ = 0.55;
  double cost_scaling_factor_ = 10.0;
  double inscribed_param_ = -1.0;
  double circumscribed_param_ = -1.0;
  Matrix footprint_param_;
  double robot_radius_ = 0.0;
  std::string map_file_;
  std::string map_values_ = "occupancy";
  bool use_map_ = true;
  int static_lethal_threshold_ = 100;
  bool trinary_costmap_ = true;

  // derived
  double inscribed_ = 0.0, circumscribed_ = 0.0;
  costmap2d::Polygon footprint_;
  int horizon_ = 0;
  int ext_vehicle_[2] = {-1, -1};
  obstacles::ObstacleParams P_{};

  // costmaps
  const VoxelGrid* map_ = nullptr;
  costmap2d::OccupancyMirror mirror_;  ///< this cost's copy of the occupancy layer
  costmap2d::Costmap2D static_;   ///< the map file's costs (empty without one)
  bool has_static_ = false;
  costmap2d::Costmap2D base_;  ///< static and occupancy combined
  costmap2d::Costmap2D inflated_;
  costmap2d::InflationLayer inflation_;

  friend class ObstaclesCostCuda;
  std::unique_ptr<CostCuda> cuda_;
};

/// `cost_critic`: Nav2's CostCritic on the same costmap (docs/ground_critics.md,
/// "cost_critic"): every trajectory_point_step-th pose, a collision scores
/// collision_cost, a centre value >= near_collision_cost critical_cost, any
/// other value itself (away from the goal); the sum times cost_weight / 254
/// over the number of poses scored, to the cost_power.
class CostCriticCost final : public ObstaclesCost {
 public:
  CostCriticCost() : ObstaclesCost(true) {}
};

}  // namespace mppi::plugins
