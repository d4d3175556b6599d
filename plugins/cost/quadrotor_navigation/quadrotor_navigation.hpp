// The paper's quadrotor navigation cost as a cost plugin (`quadrotor_navigation`).
//
// Running cost per predicted state (see navigation_cost_math.hpp for the
// formula, which is also the scalar/GPU reference):
//   goal term with Q = q_slow when Reference::speed_limit <= speed_switch, else q_fast;
//   C1: below ground_height, or the map cell at the position is occupied (with
//       unknown_policy deciding how unknown cells count; no map -> ground only),
//       weighted w_collision * (1 + |v|^2 / collision_speed^2) when collision_speed > 0;
//   clearance (clearance_radius > 0): w_clearance times the share of 10 points
//       at clearance_radius around the position whose cells count as occupied;
//   C2: speed above Reference::speed_limit, |cos phi| or |cos theta| below
//       min_cos_attitude, or above the ceiling.
// Terminal cost: terminal_weight * goal term of x_T (0 by default: the paper
// has no terminal cost).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/voxel_grid.hpp"
#include "navigation_cost_math.hpp"

namespace mppi {
namespace plugins {

class QuadrotorNavigationCost : public Cost {
 public:
  QuadrotorNavigationCost() = default;

  void set_reference(const Reference& ref) override;
  void running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                    int stride) const override;
  void terminal_cost(const BatchView<const float>& x_final, float* out) const override;

  /// The per-state parameters in force for the current reference.
  const quad::NavCostParams& nav_params() const { return nav_; }
  /// Point the cost at a map directly (tests, tools); on_init takes ctx.map.
  void set_map(const VoxelGrid* map) { map_ = map; }
  /// Re-derive the tables from the members (after changing parameters by hand).
  void refresh() {
    apply_options();
    rebuild();
  }

  static constexpr int kChunk = 64;

#ifdef MPPI_PLUGIN_HAS_CUDA
  CostCuda* cuda() override;  // navigation_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;
  bool on_parameter_changed(const std::string& name, std::string* error) override;

 private:
  enum class UnknownPolicy { kFree, kOccupied, kPenalty };
  void apply_options();  ///< string parameters to enums (init and parameter changes)
  void rebuild();        ///< the per-state tables for the current reference
  /// On the reference provider's landing leg (extension value `landing`, when it declares one).
  bool landing() const {
    return landing_index_ >= 0 && reference_.extension[static_cast<std::size_t>(landing_index_)] != 0.f;
  }

  // parameters
  std::vector<double> q_slow_{2.5, 2.5, 5, 1, 1, 50, 0, 0, 0, 0, 0, 0};
  std::vector<double> q_fast_{5, 5, 15, 30, 30, 50, 0, 0, 0, 0, 0, 0};
  double speed_switch_ = 1.5;
  double w_collision_ = 1e8, w_limits_ = 1e5;
  double ground_height_ = 0.0, ceiling_ = 8.5, min_cos_ = 0.1;
  std::string unknown_policy_ = "free";
  double unknown_penalty_ = 1e4;
  double collision_radius_ = 0.0;
  double clearance_radius_ = 0.0, w_clearance_ = 0.0, collision_speed_ = 0.0;
  double terminal_weight_ = 0.0;
  double goal_linear_beyond_ = 0.0;
  double ground_clearance_ = 0.0;

  // derived
  UnknownPolicy unknown_ = UnknownPolicy::kFree;
  int landing_index_ = -1;
  const VoxelGrid* map_ = nullptr;
  quad::NavCostParams nav_{};
  int active_[quad::kStateDim] = {};
  int n_active_ = 0;
  friend class NavigationCuda;
  std::unique_ptr<CostCuda> cuda_;  // GPU half (navigation_cuda.cu), made on first use
};

}  // namespace plugins
}  // namespace mppi
