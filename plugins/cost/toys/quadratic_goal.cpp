#include "quadratic_goal.hpp"

#include <cmath>

#include <fmt/format.h>

#include "mppi/abi.hpp"
#include "mppi/dynamics.hpp"

namespace mppi::plugins {

void QuadraticGoalCost::on_declare_parameters(ParameterDeclarer& p) {
  p.add("q", &q_, std::vector<double>{}).required().at_least(0.0)
      .describe("diagonal state weights Q (one per state element)");
  p.add("goal", &goal_, std::vector<double>{}).describe("goal state (one per state element; zeros if omitted)");
  p.add("terminal_weight", &terminal_weight_, 0.0).at_least(0.0)
      .describe("terminal cost = terminal_weight * (x_T - g)' Q (x_T - g)");
  p.add("reference_dims", &reference_dims_, 0).range(0, 3)
      .describe("the first n goal entries follow the mission's current goal position");
}

bool QuadraticGoalCost::on_validate(std::string* error) const {
  if (q_.empty()) {
    *error = "q must list one weight per state element";
    return false;
  }
  if (!goal_.empty() && goal_.size() != q_.size()) {
    *error = fmt::format("goal has {} entries but q has {}", goal_.size(), q_.size());
    return false;
  }
  for (std::size_t i = 0; i < q_.size(); ++i)
    if (!(q_[i] >= 0) || !std::isfinite(q_[i])) {
      *error = fmt::format("q[{}] = {} must be finite and >= 0", i, q_[i]);
      return false;
    }
  if (reference_dims_ > static_cast<int>(q_.size())) {
    *error = fmt::format("reference_dims = {} exceeds the {} state elements", reference_dims_, q_.size());
    return false;
  }
  return true;
}

void QuadraticGoalCost::on_init(const InitContext& ctx) {
  if (ctx.dynamics && ctx.dynamics->nx() != static_cast<int>(q_.size()))
    throw PluginError(fmt::format("q has {} entries but dynamics '{}' has {} states; give one weight per state",
                                  q_.size(), ctx.dynamics->instance_name(), ctx.dynamics->nx()));
  prepare(static_cast<int>(q_.size()));
}

void QuadraticGoalCost::configure(std::vector<double> q, std::vector<double> goal, double terminal_weight,
                                  int reference_dims) {
  q_ = std::move(q);
  goal_ = std::move(goal);
  terminal_weight_ = terminal_weight;
  reference_dims_ = reference_dims;
  std::string why;
  if (!on_validate(&why)) throw PluginError(why);
  prepare(static_cast<int>(q_.size()));
}

void QuadraticGoalCost::prepare(int nx) {
  nx_ = nx;
  qf_.assign(nx, 0.f);
  gf_.assign(nx, 0.f);
  for (int i = 0; i < nx; ++i) {
    qf_[i] = static_cast<float>(q_[i]);
    gf_[i] = goal_.empty() ? 0.f : static_cast<float>(goal_[i]);
  }
  set_reference(reference_);
}

void QuadraticGoalCost::set_reference(const Reference& ref) {
  reference_ = ref;
  for (int i = 0; i < reference_dims_ && i < nx_; ++i) gf_[i] = static_cast<float>(ref.goal.position[i]);
}

void QuadraticGoalCost::running_cost(const BatchView<const float>& x, const BatchView<const float>&,
                                     float* out, int stride) const {
  const int n = x.lanes;
  for (int t = 0; t < x.steps; ++t) {
    float* o = out + static_cast<std::size_t>(t) * stride;
    for (int l = 0; l < n; ++l) o[l] = 0.f;
    for (int i = 0; i < nx_; ++i) {
      const float q = qf_[i], g = gf_[i];
      if (q == 0.f) continue;
      const float* xi = x.at(t, i);
      for (int l = 0; l < n; ++l) {
        const float d = xi[l] - g;
        o[l] += q * d * d;
      }
    }
  }
}

void QuadraticGoalCost::terminal_cost(const BatchView<const float>& xf, float* out) const {
  const int n = xf.lanes;
  const float w = static_cast<float>(terminal_weight_);
  for (int l = 0; l < n; ++l) out[l] = 0.f;
  if (w == 0.f) return;
  for (int i = 0; i < nx_; ++i) {
    const float q = qf_[i] * w, g = gf_[i];
    const float* xi = xf.at(0, i);
    for (int l = 0; l < n; ++l) {
      const float d = xi[l] - g;
      out[l] += q * d * d;
    }
  }
}

}  // namespace mppi::plugins
