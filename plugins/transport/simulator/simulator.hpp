// The `simulator` transport: a built-in quadrotor world in simulated time.
//
// Lock-step contract (ClockMode::kSimulated): each control cycle the executive
// calls advance_to(t), latest_state(), send_command(cmd) (cmd.computation_time
// measured), report(r); finished() is polled; stop() always ends the run.
//
//  * plant: the true vehicle (sim_models.hpp) at physics_dt (500 Hz), with
//    mass and inertia off the nominal values by factors drawn per trial
//    uniformly in [1 - model_error, 1 + model_error] from the trial seed;
//  * commands: u -> rotor speeds through the dynamics plugin's
//    command_to_actuators() (allocation + clamping in rotor-speed space),
//    applied `delay` after the state they were computed from (the measured
//    computation time by default, as on a real vehicle);
//  * sensors + estimator: what latest_state() returns, converted to the
//    dynamics' layout by Dynamics::state_from_odometry();
//  * collisions: a sphere of `radius` against the exact world geometry (or the
//    ground-truth grid) and the ground; touching down during the landing leg
//    slower than touchdown_speed is a landing, not a collision; contacts closer
//    than collision_merge_time count once;
//  * outputs: metrics() for summary.json and trajectory.csv (one row per
//    control step) written through a preallocated buffer, flushed every
//    flush_rows rows from report() and by stop().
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
#include "mppi/world/progress.hpp"
#include "sim_models.hpp"

namespace mppi {
namespace sim {

class Simulator : public Transport {
 public:
  Simulator();
  ~Simulator() override;

  ClockMode clock_mode() const override { return ClockMode::kSimulated; }
  void start() override;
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
  Plant& mutable_plant() { return plant_; }
  const Estimator& estimator() const { return estimator_; }
  double mass_factor() const { return mass_factor_; }
  double inertia_factor() const { return inertia_factor_; }
  int collisions() const { return n_collisions_; }
  const std::array<double, 3>& wind_force() const { return wind_f_; }
  double energy_wh() const { return energy_wh_; }
  double distance_m() const { return distance_; }
  /// Collision test of one point (obstacles and ground) as the simulator
  /// does it each physics step; `landing` as if in the landing leg.
  bool contact(const double* p, double vz, bool landing) const;
  /// One contact event at time t (merging within collision_merge_time).
  void register_contact(double t);
  /// Rotor-speed command currently applied to the plant.
  const std::array<double, 4>& applied_rotor_command() const { return w_cmd_; }
  /// Wind statistics over the physics steps so far: mean and std per axis.
  void wind_stats(double* mean, double* stddev) const;

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void physics_step();
  void update_outputs();
  void commit_row();
  void flush_rows();
  bool obstacle_contact(const double* p) const;

  // ---- parameters ----
  double physics_dt_ = 0.002;
  double mass_ = 0.716;
  std::vector<double> inertia_{0.007, 0.007, 0.012};
  double arm_length_ = 0.17, kF_ = 8.54858e-6, kM_ = 0.016;
  double min_rotor_speed_ = 0.0, max_rotor_speed_ = 838.0, gravity_ = 9.81;
  double tau_up_ = 0.0125, tau_down_ = 0.025, rotor_drag_ = 8.06428e-5;
  double model_error_ = 0.10, mass_factor_param_ = 0.0, inertia_factor_param_ = 0.0;
  bool wind_ = true;
  std::vector<double> wind_mean_{1.0, 0.0, 0.0};
  double wind_variance_ = 0.5;
  std::vector<double> gust_mean_{0.0, 1.0, 0.0};
  double gust_variance_ = 0.5, gust_period_ = 20.0, gust_duration_ = 5.0;
  bool noise_ = true;
  SensorParams sensor_;
  EstimatorParams est_params_;
  std::string estimator_mode_ = "filter";
  std::string delay_mode_ = "measured";
  bool use_truth_ = false;   ///< estimator_mode_ == "truth" (cached for the physics loop)
  bool fixed_delay_ = false; ///< delay_mode_ == "fixed"
  double delay_ = 0.0;
  double radius_ = 0.27, ground_height_ = 0.0, rest_height_ = 0.05;
  double touchdown_speed_ = 2.0, merge_time_ = 0.1;
  bool end_on_collision_ = true;
  bool write_trajectory_ = true;
  int flush_every_ = 250;

  // ---- context ----
  const Dynamics* dyn_ = nullptr;
  const WorldGeometry* geometry_ = nullptr;
  const VoxelGrid* world_ = nullptr;
  MissionSpec mission_;
  std::uint64_t seed_ = 0;
  int nx_ = 0, nu_ = 0;

  // ---- state ----
  Plant plant_;
  Wind wind_model_;
  Estimator estimator_;
  double mass_factor_ = 1.0, inertia_factor_ = 1.0;
  std::int64_t steps_ = 0;
  double t_ = 0.0;
  std::array<double, 4> w_cmd_{};
  std::array<double, 3> wind_f_{};
  struct Pending { double time; std::array<double, 4> w; };
  static constexpr int kQueue = 32;
  std::array<Pending, kQueue> queue_{};
  int q_head_ = 0, q_size_ = 0;
  ActuatorsData actuators_;
  OdometryData odom_;
  std::string conv_error_;
  std::vector<float> x_est_, x_true_;
  bool have_est_ = false;
  std::uint64_t rejected_states_ = 0, rejected_commands_ = 0;

  // mission/metrics (on the true trajectory)
  MissionProgress progress_{MissionSpec{}};
  bool landing_phase_ = false;
  // the end of the mission (reference extension values, read at init)
  bool land_ = false;
  double landing_height_ = 0.0, landed_tolerance_ = 0.15, landed_speed_ = 0.3;
  int landing_index_ = -1;
  bool airborne_ = false;
  bool done_ = false;
  std::string done_reason_;
  double end_time_ = 0.0;
  bool mission_complete_ = false;
  int n_collisions_ = 0;
  double last_contact_t_ = -std::numeric_limits<double>::infinity();
  double distance_ = 0.0, energy_wh_ = 0.0, max_speed_ = 0.0;
  std::array<double, 3> prev_p_{};
  double wind_sum_[3] = {0, 0, 0}, wind_sq_[3] = {0, 0, 0};
  std::int64_t wind_n_ = 0;
  double est_err_sq_ = 0.0;
  std::int64_t est_err_n_ = 0;

  // trajectory output
  std::FILE* file_ = nullptr;
  int ncols_ = 0;
  std::vector<double> row_;   ///< row being assembled
  bool row_pending_ = false;
  std::vector<double> rows_;  ///< flush_every_ committed rows
  int nrows_ = 0;
  std::vector<char> line_;    ///< formatting buffer
  bool stopped_ = false;
};

}  // namespace sim
}  // namespace mppi
