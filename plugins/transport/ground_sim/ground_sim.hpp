// The `ground_sim` transport: a ground robot in a 2D world, simulated time.
//
// Lock-step (ClockMode::kSimulated): each control cycle the executive calls
// advance_to(t), latest_state(), send_command(cmd), report(r); finished() is
// polled; stop() ends the run.
//
//  * plant (plant.hpp): a motion model of mppi/ground/models.hpp with its own
//    parameters (model error), velocity and acceleration limits, actuator
//    lag and wheel slip, stepped at physics_dt;
//  * commands: the controller's u, matched to the plant's channels by name
//    (a channel the controller lacks gets 0), applied `delay` after the state
//    they were computed from (the measured computation time by default);
//  * estimator (what latest_state() returns): `truth`, or `odometry`: dead
//    reckoning of the wheel odometry (the reached velocities, before slip,
//    plus seeded Gaussian noise) corrected at localization_rate by a noisy
//    absolute pose fix with gain localization_gain;
//  * collisions: the footprint (a disc or a polygon) against the world's
//    exact geometry, through WorldGeometry::planar() when it has one (else a
//    disc through WorldGeometry::distance(), or the world grid); contacts
//    closer than collision_merge_time count once;
//  * end: the last goal reached (mission.goal_tolerance, and
//    mission.yaw_tolerance for a goal with a heading), a collision
//    (end_on_collision), or mission.timeout;
//  * outputs: metrics() (summary.json) and trajectory.csv, one row per control
//    step; rollouts.csv with snapshots of the sampled rollouts when the
//    controller records them (controller.visualize_rollouts).
#pragma once

#include <array>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/mission.hpp"
#include "mppi/transport.hpp"
#include "mppi/voxel_grid.hpp"
#include "mppi/world/geometry.hpp"
#include "mppi/world/planar.hpp"
#include "mppi/world/progress.hpp"
#include "plant.hpp"

namespace mppi {
namespace gsim {

/// The estimator state fed to the controller.
struct EstimateState {
  double x = 0.0, y = 0.0, theta = 0.0;
  double vx = 0.0, vy = 0.0, wz = 0.0;
};

class GroundSim final : public Transport {
 public:
  GroundSim();
  ~GroundSim() override;

  ClockMode clock_mode() const override { return ClockMode::kSimulated; }
  double now() const override { return t_; }
  StateSample latest_state() override;
  void send_command(const CommandOut& cmd) override;
  void advance_to(double t) override;
  void report(const IterationReport& r) override;
  bool finished(std::string* reason) const override;
  void stop() override;
  std::vector<Metric> metrics() const override;
  const float* true_state() const override { return x_true_.data(); }

  // ---- for tests and tools ----
  const Plant& plant() const { return plant_; }
  const EstimateState& estimate() const { return est_; }
  /// The command applied to the plant now (plant channels).
  const std::array<float, ground::kMaxChannels>& applied_command() const { return u_applied_; }
  int collisions() const { return n_collisions_; }
  bool success() const { return success_; }
  /// Clearance of the footprint at a pose, as the simulator computes it each step.
  double clearance(double x, double y, double yaw) const;
  double min_clearance() const { return min_clearance_; }
  double path_length() const { return distance_; }

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void build_plant_params(ground::ModelParams* P) const;
  void apply_due();
  void physics_step();
  void estimator_step(double dt);
  void update_outputs();
  void flush();

  // ---- parameters ----
  std::string model_ = "auto";
  double physics_dt_ = 0.005;
  double vx_max_ = 0.5, vx_min_ = -0.35, vy_max_ = 0.5, wz_max_ = 1.9;
  std::string steering_ = "angle";
  double wheelbase_ = 0.5, min_turning_radius_ = 0.2;
  double wheel_radius_ = 1.0, track_width_ = 1.0, wheel_speed_min_ = -0.35, wheel_speed_max_ = 0.5;
  bool accel_on_ = true;
  double ax_max_ = 3.0, ax_min_ = -3.0, ay_max_ = 3.0, ay_min_ = -3.0, az_max_ = 3.5;
  double steering_rate_max_ = 1.0, wheel_accel_max_ = 1.0;
  double tau_ = 0.0;
  std::string delay_mode_ = "measured";
  double delay_ = 0.0;
  SlipParams slip_;
  std::string estimator_mode_ = "truth";
  std::vector<double> odom_noise_{0.0, 0.0};
  double loc_rate_ = 10.0;
  std::vector<double> loc_noise_{0.0, 0.0};
  double loc_gain_ = 0.2;
  double radius_ = 0.3;
  std::vector<double> footprint_;
  double merge_time_ = 0.1;
  bool end_on_collision_ = true;
  bool write_trajectory_ = true;
  double rollout_period_ = 1.0;

  // ---- context ----
  const Dynamics* dyn_ = nullptr;
  const WorldGeometry* geometry_ = nullptr;
  const PlanarGeometry* planar_ = nullptr;
  const VoxelGrid* world_ = nullptr;
  MissionSpec mission_;
  std::uint64_t seed_ = 0;
  int nx_ = 0, nu_ = 0;
  std::string plant_model_, plant_steering_;  ///< `model` and `steering` resolved (auto)
  bool use_truth_ = true, fixed_delay_ = false;
  /// For each plant channel, the index of the controller's control of that name (-1: none).
  std::array<int, ground::kMaxChannels> channel_of_{-1, -1, -1};
  std::vector<std::string> channel_names_;

  // ---- state ----
  Plant plant_;
  EstimateState est_;
  std::int64_t steps_ = 0;
  double t_ = 0.0;
  std::array<float, ground::kMaxChannels> u_applied_{0, 0, 0};
  struct Pending { double time; std::array<float, ground::kMaxChannels> u; };
  static constexpr int kQueue = 256;
  std::array<Pending, kQueue> queue_{};
  int q_head_ = 0, q_size_ = 0;
  double next_fix_ = 0.0;
  std::uint64_t fixes_ = 0;
  OdometryData odom_;
  std::string conv_error_;
  std::vector<float> x_est_, x_true_;
  std::vector<float> last_cmd_;
  bool fresh_ = true;
  std::uint64_t rejected_states_ = 0;

  // ---- mission and metrics (on the true trajectory) ----
  MissionProgress progress_{MissionSpec{}};
  bool done_ = false, success_ = false;
  std::string done_reason_;
  double end_time_ = 0.0;
  int n_collisions_ = 0;
  double last_contact_t_ = -std::numeric_limits<double>::infinity();
  double distance_ = 0.0, max_speed_ = 0.0, speed_time_ = 0.0;
  double min_clearance_ = std::numeric_limits<double>::infinity();
  double prev_x_ = 0.0, prev_y_ = 0.0;
  // jerk: finite differences of the body acceleration at the control rate
  double prev_v_[2] = {0, 0}, prev_a_[2] = {0, 0}, prev_report_t_ = 0.0;
  int jerk_samples_ = 0;
  double jerk_sq_ = 0.0, jerk_time_ = 0.0, est_err_sq_ = 0.0;
  std::int64_t est_err_n_ = 0;
  double reverse_distance_ = 0.0, reverse_time_ = 0.0;  ///< while the true forward speed is negative
  // yaw oscillation: finite differences of the true yaw rate at the control rate
  double prev_wz_ = 0.0, yaw_acc_sq_ = 0.0, yaw_acc_time_ = 0.0;
  int wz_samples_ = 0;
  // tracking: the true position's distance to the reference path, at every report
  double path_err_sq_ = 0.0, path_err_max_ = 0.0;
  std::int64_t path_err_n_ = 0;

  // ---- outputs ----
  std::FILE* file_ = nullptr;
  std::FILE* rollouts_ = nullptr;
  std::vector<char> buffer_, rollout_buffer_;
  double next_rollout_t_ = 0.0;
  int rollout_snapshots_ = 0;
};

}  // namespace gsim
}  // namespace mppi
