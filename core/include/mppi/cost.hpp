// mppi/cost.hpp - state costs q(x) and terminal costs phi(x).
//
// A pipeline lists any number of cost instances, each with a weight; the core
// sums weight * cost in double per rollout. The control terms of the modified
// running cost (1/2 u'Ru, (1-1/nu)/2 du'R du, u'R du) belong to the core.
// InitContext gives costs: dynamics (sizes and meaning), map (may be null),
// horizon, dt.
#pragma once

#include "mppi/cuda.hpp"
#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

class Cost : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kCost; }

  /// Called once per control cycle, before the rollouts (not hot path, but
  /// must not allocate: it runs inside the loop).
  virtual void set_reference(const Reference& ref) { reference_ = ref; }
  const Reference& reference() const { return reference_; }

  /// Hot path. `x` holds the predicted states x_1..x_T of a block (steps ==
  /// T), `u` the applied controls u_0..u_{T-1}; write the running cost of
  /// step t for lane l to out[t * stride + l] (overwrite, do not add).
  virtual void running_cost(const BatchView<const float>& x, const BatchView<const float>& u,
                            float* out, int stride) const = 0;

  /// Hot path. Terminal cost of x_T (a view with steps == 1) into out[lane]
  /// (overwrite). Zero by default.
  virtual void terminal_cost(const BatchView<const float>& x_final, float* out) const;

  /// The GPU implementation, or null.
  virtual CostCuda* cuda() { return nullptr; }
  bool has_cuda() const override { return const_cast<Cost*>(this)->cuda() != nullptr; }

 protected:
  Reference reference_;
};

}  // namespace mppi
