// Small models for tests, examples and benchmarks of the optimizer.
//  double_integrator: state [p (dims), v (dims)], control acceleration a (dims),
//                     p+ = p + v dt, v+ = v + a dt (explicit Euler), |a_i| <= max_accel.
//  unicycle:          state [x, y, theta], control [v, omega],
//                     x+ = x + v cos(theta) dt, y+ = y + v sin(theta) dt, theta+ = theta + omega dt.
#pragma once

#include <memory>

#include "mppi/dynamics.hpp"

namespace mppi::plugins {

class DoubleIntegrator : public Dynamics {
 public:
  DoubleIntegrator();
  const VectorSpec& state_spec() const override { return state_; }
  const VectorSpec& control_spec() const override { return control_; }
  void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
            const BatchView<float>& x_next) const override;
  void control_bounds(float* lo, float* hi) const override;
  void project_controls(const BatchView<float>& u) const override;  // vectorised box clamp
  bool state_from_odometry(const OdometryData& odom, float* x, std::string* error) const override;
  bool odometry_from_state(const float* x, OdometryData* odom, std::string* error) const override;
  /// Position in the first `dims` elements (x, y, z); no heading.
  bool declare_pose_layout(PoseLayout* out) const override;

  /// Direct configuration (tests): dims 1..3, symmetric acceleration bound (inf = none).
  void configure(int dims, double max_accel);
#ifdef MPPI_PLUGIN_HAS_CUDA
  DynamicsCuda* cuda() override;  // toys_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void build_specs();
  int dims_ = 2;
  double max_accel_ = 5.0;
  VectorSpec state_, control_;
  friend class DoubleIntegratorCuda;
  std::unique_ptr<DynamicsCuda> cuda_;  // GPU half (toys_cuda.cu), made on first use
};

class Unicycle : public Dynamics {
 public:
  Unicycle();
  const VectorSpec& state_spec() const override { return state_; }
  const VectorSpec& control_spec() const override { return control_; }
  void step(const BatchView<const float>& x, const BatchView<const float>& u, float dt,
            const BatchView<float>& x_next) const override;
  void control_bounds(float* lo, float* hi) const override;
  void project_controls(const BatchView<float>& u) const override;  // vectorised box clamp
  void normalize_state(float* x) const override;
  bool state_from_odometry(const OdometryData& odom, float* x, std::string* error) const override;
  bool odometry_from_state(const float* x, OdometryData* odom, std::string* error) const override;

  void configure(double max_speed, double max_turn_rate, double min_speed);
#ifdef MPPI_PLUGIN_HAS_CUDA
  DynamicsCuda* cuda() override;  // toys_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;

 private:
  double max_speed_ = 1.0, min_speed_ = -1.0, max_turn_rate_ = 2.0;
  VectorSpec state_, control_;
  friend class UnicycleCuda;
  std::unique_ptr<DynamicsCuda> cuda_;  // GPU half (toys_cuda.cu), made on first use
};

}  // namespace mppi::plugins
