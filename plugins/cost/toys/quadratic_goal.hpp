// quadratic_goal: q(x) = sum_i Q_i (x_i - g_i)^2 per step and
// phi(x_T) = terminal_weight * sum_i Q_i (x_i - g_i)^2.
// The goal g comes from `goal` (nx values, zeros by default); with
// reference_dims = n > 0 its first n entries follow the Reference position
// set by the executive every cycle (e.g. 2 for a planar double integrator).
#pragma once

#include <memory>
#include <vector>

#include "mppi/cost.hpp"

namespace mppi::plugins {

class QuadraticGoalCost : public Cost {
 public:
  void set_reference(const Reference& ref) override;
  void running_cost(const BatchView<const float>& x, const BatchView<const float>& u, float* out,
                    int stride) const override;
  void terminal_cost(const BatchView<const float>& x_final, float* out) const override;

  /// Direct configuration (tests). q and goal must have nx entries (goal may be empty).
  void configure(std::vector<double> q, std::vector<double> goal, double terminal_weight,
                 int reference_dims = 0);
#ifdef MPPI_PLUGIN_HAS_CUDA
  CostCuda* cuda() override;  // quadratic_goal_cuda.cu
#endif

 protected:
  void on_declare_parameters(ParameterDeclarer& p) override;
  bool on_validate(std::string* error) const override;
  void on_init(const InitContext& ctx) override;

 private:
  void prepare(int nx);
  std::vector<double> q_, goal_;
  double terminal_weight_ = 0.0;
  int reference_dims_ = 0;
  int nx_ = 0;
  std::vector<float> qf_, gf_;
  friend class QuadraticGoalCuda;
  std::unique_ptr<CostCuda> cuda_;  // GPU half (quadratic_goal_cuda.cu), made on first use
};

}  // namespace mppi::plugins
