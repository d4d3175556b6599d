// Ground-robot critics with Nav2 MPPI's semantics and parameter names, one
// cost plugin each (docs/ground_critics.md):
//   constraint, goal, goal_angle, path_follow, path_align, path_angle,
//   prefer_forward, twirling, velocity_deadband.
//
// Conventions:
//  * the pose comes from the dynamics' pose layout (x, y and the heading);
//  * velocities are found by element name, `vx`, `vy`, `wz`, in the state
//    spec first (the velocities reached), else in the control spec; a critic
//    that needs one the model lacks fails at init naming the element;
//  * the vehicle's position: the reference provider's extension values
//    `vehicle_x`, `vehicle_y` (and `vehicle_yaw`) when it declares them, else
//    the path progress `path_index`, else each rollout's first predicted
//    pose (GroundCritic::gate_source());
//  * costs per step such that a rollout's steps sum to the Nav2 score
//    (ground_critics_math.hpp); path_follow, which scores the final pose,
//    writes its score at the last step (running costs see x_1 for the gate,
//    a terminal cost would not); no critic has a terminal cost;
//    cost_weight and cost_power are the critic's, the pipeline's `weight`
//    multiplies the whole (1 reproduces Nav2).
// The CUDA half (ground_critics_cuda.cu) runs the same formulas, one thread
// per rollout, with the CriticParams in its refresh slice.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ground_critics_math.hpp"
#include "mppi/cost.hpp"

namespace mppi::plugins {

class GroundCritic : public Cost {
 public:
  void set_reference(const Reference& ref) override;
  void running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                    int stride) const override;

  /// The values the terms read this cycle.
  const ground::CriticParams& params() const { return P_; }
  /// How the activation is decided this cycle (ground::Gate).
  int gate_source() const { return P_.gate; }

  static constexpr int kChunk = 64;

#ifdef MPPI_PLUGIN_HAS_CUDA
  CostCuda* cuda() override;  // ground_critics_cuda.cu
#endif

 protected:
  explicit GroundCritic(ground::Kind kind) { P_.kind = kind; }

  void on_declare_parameters(ParameterDeclarer& p) final;
  bool on_validate(std::string* error) const final;
  void on_init(const InitContext& ctx) final;
  bool on_parameter_changed(const std::string& name, std::string* error) final;

  /// The plugin's name (errors) and its own parameters.
  virtual const char* critic_name() const = 0;
  virtual void declare_critic(ParameterDeclarer& p) = 0;
  virtual bool validate_critic(std::string* error) const { (void)error; return true; }

  // Elements a critic needs (init fails without them) or uses when present.
  enum Need : unsigned { kNeedYaw = 1u, kNeedVx = 2u, kNeedVy = 4u, kNeedWz = 8u };
  virtual unsigned needs() const = 0;
  virtual unsigned optional() const { return 0u; }

  /// Declares cost_weight and cost_power with the critic's Nav2 defaults.
  void declare_weight(ParameterDeclarer& p, double weight);
  /// Declares threshold_to_consider (name given: twirling's is xy_goal_tolerance).
  void declare_threshold(ParameterDeclarer& p, const char* name, double def, const char* what);
  /// Declares path_capacity (the path critics).
  void declare_path_capacity(ParameterDeclarer& p);

  // Parameters (each critic declares the ones it uses).
  double cost_weight_ = 1.0;
  int cost_power_ = 1;
  double threshold_ = 0.0;
  double vx_max_ = 0.5, vx_min_ = -0.35, vy_max_ = 0.5, wz_max_ = 1.9;
  std::vector<double> deadband_{0.0, 0.0, 0.0};
  bool symmetric_yaw_tolerance_ = false;
  int offset_from_furthest_ = 0;
  int trajectory_point_step_ = 4;
  double max_path_occupancy_ratio_ = 0.07;
  bool use_path_orientations_ = false;
  double max_angle_to_furthest_ = 0.785398;
  int mode_ = 0;

 private:
  void rebuild();  ///< P_ from the parameters and the current reference (no allocation)
  int nearest_path_pose(float x, float y) const;
  /// The path pose an arc length `reach` beyond `from`, or the last one.
  int pose_beyond(int from, double reach) const;
  double remaining_length(int from) const;

  ground::CriticParams P_{};
  int horizon_ = 0;
  double dt_ = 0.0;
  int ext_vehicle_[3] = {-1, -1, -1};  ///< vehicle_x, vehicle_y, vehicle_yaw
  int ext_path_index_ = -1;
  int path_capacity_ = 1024;
  std::vector<float> path_;            ///< x, y, z, yaw per pose (path_capacity_ poses)
  int path_n_ = 0;
  std::uint64_t path_version_ = 0;
  bool path_seen_ = false;
  friend class GroundCriticCuda;
  std::unique_ptr<CostCuda> cuda_;  // GPU half (ground_critics_cuda.cu), made on first use
};

/// Velocities beyond vx_max, vx_min, vy_max and wz_max; a Reference::speed_limit
/// below vx_max scales the four limits by speed_limit / vx_max (Nav2's speed
/// limit), so rollouts are scored under it on both backends (CriticParams).
class ConstraintCritic final : public GroundCritic {
 public:
  ConstraintCritic() : GroundCritic(ground::kConstraint) {}
 protected:
  const char* critic_name() const override { return "constraint"; }
  void declare_critic(ParameterDeclarer& p) override;
  bool validate_critic(std::string* error) const override;
  unsigned needs() const override { return kNeedVx; }
  unsigned optional() const override { return kNeedVy | kNeedWz; }
};

class GoalCritic final : public GroundCritic {
 public:
  GoalCritic() : GroundCritic(ground::kGoal) {}
 protected:
  const char* critic_name() const override { return "goal"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return 0u; }
};

class GoalAngleCritic final : public GroundCritic {
 public:
  GoalAngleCritic() : GroundCritic(ground::kGoalAngle) {}
 protected:
  const char* critic_name() const override { return "goal_angle"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return kNeedYaw; }
};

class PathFollowCritic final : public GroundCritic {
 public:
  PathFollowCritic() : GroundCritic(ground::kPathFollow) {}
 protected:
  const char* critic_name() const override { return "path_follow"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return 0u; }
};

class PathAlignCritic final : public GroundCritic {
 public:
  PathAlignCritic() : GroundCritic(ground::kPathAlign) {}
 protected:
  const char* critic_name() const override { return "path_align"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return use_path_orientations_ ? kNeedYaw : 0u; }
};

class PathAngleCritic final : public GroundCritic {
 public:
  PathAngleCritic() : GroundCritic(ground::kPathAngle) {}
 protected:
  const char* critic_name() const override { return "path_angle"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return kNeedYaw; }
};

class PreferForwardCritic final : public GroundCritic {
 public:
  PreferForwardCritic() : GroundCritic(ground::kPreferForward) {}
 protected:
  const char* critic_name() const override { return "prefer_forward"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return kNeedVx; }
};

class TwirlingCritic final : public GroundCritic {
 public:
  TwirlingCritic() : GroundCritic(ground::kTwirling) {}
 protected:
  const char* critic_name() const override { return "twirling"; }
  void declare_critic(ParameterDeclarer& p) override;
  unsigned needs() const override { return kNeedWz; }
};

class VelocityDeadbandCritic final : public GroundCritic {
 public:
  VelocityDeadbandCritic() : GroundCritic(ground::kVelocityDeadband) {}
 protected:
  const char* critic_name() const override { return "velocity_deadband"; }
  void declare_critic(ParameterDeclarer& p) override;
  bool validate_critic(std::string* error) const override;
  unsigned needs() const override { return kNeedVx | kNeedWz; }
  unsigned optional() const override { return kNeedVy; }
};

}  // namespace mppi::plugins
