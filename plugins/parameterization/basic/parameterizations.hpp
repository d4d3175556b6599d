// The `direct`, `smooth` and `spline` control parameterisations
// (mppi/parameterization.hpp).
//   direct: theta = u (the optimizer's own path, bit for bit).
//   smooth: theta is the control's rate of change (SMPPI): u_t = u_{t-1} + dt theta_t
//           from the last command sent (the anchor), with the action-smoothness cost
//           sum_j w_j (u_t,j - u_t-1,j)^2 per step on the projected controls.
//   spline: theta holds `knots` knot values per channel at the steps
//           tau_i = i (T - 1) / (knots - 1); u_t interpolates them, linearly or by a
//           cubic Catmull-Rom spline (ends extrapolated linearly, so straight lines
//           are reproduced exactly).
// Each has a device half (parameterizations_cuda.cu) with the same floats.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/parameterization.hpp"

namespace mppi::plugins {

class DirectParameterization : public Parameterization {
 public:
  bool bind(int horizon, int nu, float dt, std::string* error) override;
  int steps() const override { return T_; }
  bool identity() const override { return true; }
  void to_controls(const BatchView<const float>& theta, const float* anchor, const BatchView<float>& u) const override;
  void shift(float* theta, const float* tail) const override;
  void from_controls(const float* u, const float* anchor, float* theta) const override;
#ifdef MPPI_PLUGIN_HAS_CUDA
  ParameterizationCuda* cuda() override;  // parameterizations_cuda.cu
#endif

 private:
  int T_ = 0, nu_ = 0;
  friend class DirectParameterizationCuda;
  std::unique_ptr<ParameterizationCuda> cuda_;
};

class SmoothParameterization : public Parameterization {
 public:
  bool bind(int horizon, int nu, float dt, std::string* error) override;
  int steps() const override { return T_; }
  void to_controls(const BatchView<const float>& theta, const float* anchor, const BatchView<float>& u) const override;
  void control_cost(const BatchView<const float>& u, const float* anchor, double* step) const override;
  /// theta moves by one step; the last rate is 0 (the last control is held, whatever tail_init says).
  void shift(float* theta, const float* tail) const override;
  void from_controls(const float* u, const float* anchor, float* theta) const override;

  /// Direct configuration (tests): the smoothness weights as the YAML gives them.
  void configure(std::vector<double> smoothness) { smoothness_ = std::move(smoothness); }
#ifdef MPPI_PLUGIN_HAS_CUDA
  ParameterizationCuda* cuda() override;  // parameterizations_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;

 private:
  std::vector<double> smoothness_{0.0};
  std::vector<double> w_;  // per channel, after bind()
  int T_ = 0, nu_ = 0;
  float dt_ = 0.f;
  friend class SmoothParameterizationCuda;
  std::unique_ptr<ParameterizationCuda> cuda_;
};

class SplineParameterization : public Parameterization {
 public:
  bool bind(int horizon, int nu, float dt, std::string* error) override;
  int steps() const override { return P_; }
  void to_controls(const BatchView<const float>& theta, const float* anchor, const BatchView<float>& u) const override;
  /// Knot i takes the old curve's value one step later, tau_i + 1; past the end, `tail`.
  void shift(float* theta, const float* tail) const override;
  /// Knot i takes u at tau_i (linear between the steps).
  void from_controls(const float* u, const float* anchor, float* theta) const override;

  /// Direct configuration (tests).
  void configure(int knots, const std::string& interpolation) {
    knots_ = knots;
    interpolation_ = interpolation;
  }
  /// The knot weights of the curve at step position s in [0, T - 1]: u(s) = sum_m w[m] theta[idx[m]].
  void weights_at(double s, int* idx, float* w) const;
#ifdef MPPI_PLUGIN_HAS_CUDA
  ParameterizationCuda* cuda() override;  // parameterizations_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;

 private:
  int knots_ = 8;
  std::string interpolation_ = "linear";
  int T_ = 0, nu_ = 0, P_ = 0;
  bool cubic_ = false;
  std::vector<int> idx_;            // T x 4 knot indices
  std::vector<float> w_;            // T x 4 weights
  mutable std::vector<float> old_;  // P x nu, shift()'s copy
  friend class SplineParameterizationCuda;
  std::unique_ptr<ParameterizationCuda> cuda_;
};

}  // namespace mppi::plugins
