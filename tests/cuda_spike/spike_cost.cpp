// Spike cost plugin, CPU half: goal from the reference, weight on speed.
#include "mppi/cost.hpp"
#include "spike_model.hpp"

namespace mppi_spike {

mppi::CostCuda* make_cost_cuda(const mppi::Cost* cpu, float wv, float terminal);  // spike_cost_cuda.cu

class SpikeCost final : public mppi::Cost {
 public:
  ~SpikeCost() override { delete cuda_; }
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u,
                    float* out, int stride) const override {
    (void)u;
    const float gx = static_cast<float>(reference_.goal.position[0]);
    const float gy = static_cast<float>(reference_.goal.position[1]);
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l)
        out[t * stride + l] = cost(x(t, 0, l), x(t, 1, l), x(t, 2, l), x(t, 3, l), gx, gy, float(wv_));
  }
  void terminal_cost(const mppi::BatchView<const float>& x, float* out) const override {
    const float gx = static_cast<float>(reference_.goal.position[0]);
    const float gy = static_cast<float>(reference_.goal.position[1]);
    for (int l = 0; l < x.lanes; ++l)
      out[l] = float(terminal_) * cost(x(0, 0, l), x(0, 1, l), x(0, 2, l), x(0, 3, l), gx, gy, float(wv_));
  }
  mppi::CostCuda* cuda() override {
    if (!cuda_) cuda_ = make_cost_cuda(this, float(wv_), float(terminal_));
    return cuda_;
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("speed_weight", &wv_, 0.1).at_least(0).describe("weight on squared speed");
    p.add("terminal_weight", &terminal_, 10.0).at_least(0).describe("terminal cost factor");
  }

 private:
  double wv_ = 0.1, terminal_ = 10.0;
  mppi::CostCuda* cuda_ = nullptr;
};

}  // namespace mppi_spike

MPPI_EXPORT_PLUGIN(mppi_spike::SpikeCost, kCost, spike_goal_cost, "0.1.0",
                   "CUDA ABI spike: quadratic goal cost with a GPU kernel parallel over (t, k)");
