// The paper's 12-state quadrotor as an MPPI prediction model.
//
// State x = [x y z phi theta psi vx vy vz p q r] (world ENU position and
// velocity, ZXY Euler angles, body rates FLU), control u = [F tau_x tau_y
// tau_z] (body frame). The model math lives in mppi/quadrotor/model.hpp
// (shared with the simulator and the CUDA kernels); this class adds the
// vectorised batch step, the rotor-speed-space projection and the message
// conversions.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/dynamics.hpp"
#include "mppi/quadrotor/model.hpp"
#include "quadrotor_constants.hpp"

namespace mppi {
namespace plugins {

class QuadrotorDynamics : public Dynamics {
 public:
  QuadrotorDynamics();

  const VectorSpec& state_spec() const override { return state_spec_; }
  const VectorSpec& control_spec() const override { return control_spec_; }

  void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
            const BatchView<float>& x_next) const override;
  void project_controls(const BatchView<float>& u) const override;
  void control_bounds(float* lo, float* hi) const override;
  void nominal_control(float* u) const override;
  /// "hover" (the hover thrust) and "land" (95 % of it: a slow descent).
  std::vector<std::string> failsafe_modes() const override;
  void failsafe_control(int mode, const float* x, float* u) const override;
  static constexpr int kFailsafeHover = 0, kFailsafeLand = 1;
  void normalize_state(float* x) const override;
  void observe(const float* x, double time, const float* u_prev) override;
  void reset_observer() override;

  /// The observer's current external-acceleration estimate (world frame, m/s^2).
  const float* disturbance() const { return ext_; }
  /// Set the external acceleration directly (tests, tools; the observer, when
  /// on, goes on from this value).
  void set_disturbance(const double* a);

  bool state_from_odometry(const OdometryData& odom, float* x, std::string* error) const override;
  bool odometry_from_state(const float* x, OdometryData* odom, std::string* error) const override;
  bool command_to_actuators(const float* u, ActuatorsData* out, std::string* error) const override;
  bool command_to_wrench(const float* u, WrenchData* out, std::string* error) const override;

  /// The physical parameters in use (after init; defaults before).
  const quad::Params<double>& params() const { return params_d_; }
  bool rk4() const { return rk4_; }
  /// What the hot loops derive from the parameters (CPU and CUDA).
  const QuadConstants& constants() const { return consts_; }
  /// Set the parameters directly (tests, tools) instead of through YAML.
  void set_params(const quad::Params<double>& p, bool rk4 = false);

  /// Lanes processed per inner chunk (stack scratch for sin/cos).
  static constexpr int kChunk = 64;

#ifdef MPPI_PLUGIN_HAS_CUDA
  DynamicsCuda* cuda() override;  // quadrotor_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void apply_members();
  void step_euler(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
                  const BatchView<float>& x_next) const;

  VectorSpec state_spec_, control_spec_;
  // declared parameters
  double mass_ = 0.716;
  std::vector<double> inertia_{0.007, 0.007, 0.012};
  double arm_length_ = 0.17, kF_ = 8.54858e-6, kM_ = 0.016;
  double max_rotor_speed_ = 838.0, min_rotor_speed_ = 0.0, gravity_ = 9.81;
  std::string integrator_ = "euler";
  bool observer_on_ = false;
  double observer_tau_ = 1.0, observer_max_ = 5.0, observer_max_gap_ = 0.2;
  // observer state (control thread); ext_ is read by step() and the CUDA half
  float ext_[3] = {0.f, 0.f, 0.f};
  double ext_d_[3] = {0.0, 0.0, 0.0};
  float obs_x_[quad::kStateDim] = {};
  double obs_time_ = 0.0;
  bool obs_have_ = false;
  // derived
  quad::Params<double> params_d_;
  quad::Params<float> params_f_;
  QuadConstants consts_{};  // QuadConstants::from(params_f_), set with it
  bool rk4_ = false;
  friend class QuadrotorCuda;
  std::unique_ptr<DynamicsCuda> cuda_;  // GPU half (quadrotor_cuda.cu), made on first use
};

}  // namespace plugins
}  // namespace mppi
