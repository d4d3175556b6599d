// The ground-robot dynamics plugins: diff_drive, omni, ackermann and
// diff_drive_wheels (docs/ground.md, "Motion models").
//
// One class, GroundDynamics, holds what the four share: velocity commands
// projected onto a box (the velocity bounds), optional reached velocities in
// the state (acceleration limits, first-order actuator lag), an optional
// command delay predicted through with the commands in flight, the odometry
// conversions, theta normalisation and the `brake` failsafe. The model math
// is mppi/ground/models.hpp (shared with the CUDA kernels, ground_cuda.cu).
//
// State: [x, y, theta] (world ENU, planar), then the m reached velocities
// when acceleration limits or the lag are on (named as the controls), then
// `delay_pending` when command_delay > 0.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/ground/models.hpp"

namespace mppi {
namespace plugins {

class GroundDynamics : public Dynamics {
 public:
  enum class Steering { kAngle, kCurvature };

  explicit GroundDynamics(ground::Model model);

  const VectorSpec& state_spec() const override { return state_spec_; }
  const VectorSpec& control_spec() const override { return control_spec_; }

  void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
            const BatchView<float>& x_next) const override;
  /// The reference's speed limit scales the velocity bounds of the
  /// projection (ground::speed_factor(); control_bounds() stays the YAML's).
  void set_reference(const Reference& ref) override;
  void project_controls(const BatchView<float>& u) const override;
  void control_bounds(float* lo, float* hi) const override;
  void nominal_control(float* u) const override;
  void normalize_state(float* x) const override;
  /// Records the previous command in the ring of commands in flight (with a
  /// command delay); null (first cycle, after a failsafe) fills the ring with
  /// the nominal command.
  void observe(const float* x, double time, const float* u_prev) override;
  void reset_observer() override;

  /// "brake": decelerate every velocity to zero within the deceleration
  /// bounds (the Ackermann steering held), zero at once without limits.
  std::vector<std::string> failsafe_modes() const override { return {"brake"}; }
  void failsafe_control(int mode, const float* x, float* u) const override;
  static constexpr int kFailsafeBrake = 0;

  bool state_from_odometry(const OdometryData& odom, float* x, std::string* error) const override;
  bool odometry_from_state(const float* x, OdometryData* odom, std::string* error) const override;
  /// velocity = the command (m/s, rad/s or wheel rad/s as the controls),
  /// normalized = command / the larger magnitude of its bounds.
  bool command_to_actuators(const float* u, ActuatorsData* out, std::string* error) const override;

  /// The factor the last reference's speed limit puts on the velocity bounds (1: none).
  float speed_factor() const { return speed_factor_; }
  /// The model as the kernels see it (after init; defaults before).
  const ground::ModelParams& model_params() const { return params_; }
  /// Actuator time constant [s] (0: no lag).
  double time_constant() const { return tau_; }
  /// Commands in flight at a measured state (command_delay / dt, rounded).
  int delay_steps() const { return params_.delay_steps; }
  /// The commands in flight, oldest first (delay_steps() x nu floats).
  const float* in_flight() const { return in_flight_.data(); }
  /// The plugin's registered name ("diff_drive", ...).
  const char* plugin_name() const;

#ifdef MPPI_PLUGIN_HAS_CUDA
  DynamicsCuda* cuda() override;  // ground_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void build();  // params_ and the specs from the members
  bool check_pair(const char* lo_name, double lo, const char* hi_name, double hi, std::string* error) const;

  ground::Model model_;
  VectorSpec state_spec_, control_spec_;
  ground::ModelParams params_;
  double dt_ = 0.0;  // controller step (delay steps, brake ramp)
  float speed_factor_ = 1.f;  // the reference's speed limit on the velocity bounds (control thread)

  // declared parameters
  double vx_max_ = 0.5, vx_min_ = -0.35, vy_max_ = 0.5, wz_max_ = 1.9;
  bool accel_on_ = false;
  double ax_max_ = 3.0, ax_min_ = -3.0, ay_max_ = 3.0, ay_min_ = -3.0, az_max_ = 3.5;
  double tau_ = 0.0, delay_ = 0.0;
  // ackermann
  Steering steering_ = Steering::kAngle;
  double wheelbase_ = 0.5, min_turning_radius_ = 0.2, steering_rate_max_ = 1.0;
  bool allow_reverse_ = true;
  // diff_drive_wheels
  double wheel_radius_ = 1.0, track_width_ = 1.0, wheel_speed_min_ = -0.35, wheel_speed_max_ = 0.5;
  double wheel_accel_max_ = 1.0;

  // commands in flight (control thread): a ring of the last delay_steps
  // commands and its copy oldest first (what step() and the kernels read)
  std::array<float, ground::kMaxDelaySteps * ground::kMaxChannels> ring_{};
  std::array<float, ground::kMaxDelaySteps * ground::kMaxChannels> in_flight_{};
  int ring_head_ = 0;  // the oldest command's slot
  // brake failsafe (control thread): the last brake command while braking
  mutable std::array<float, ground::kMaxChannels> brake_u_{};
  mutable bool braking_ = false;

  friend class GroundCuda;
  std::unique_ptr<DynamicsCuda> cuda_;  // GPU half (ground_cuda.cu), made on first use
};

class DiffDriveDynamics final : public GroundDynamics {
 public:
  DiffDriveDynamics() : GroundDynamics(ground::kDiffDrive) {}
};
class OmniDynamics final : public GroundDynamics {
 public:
  OmniDynamics() : GroundDynamics(ground::kOmni) {}
};
class AckermannDynamics final : public GroundDynamics {
 public:
  AckermannDynamics() : GroundDynamics(ground::kAckermann) {}
};
class DiffDriveWheelsDynamics final : public GroundDynamics {
 public:
  DiffDriveWheelsDynamics() : GroundDynamics(ground::kWheels) {}
};

}  // namespace plugins
}  // namespace mppi
