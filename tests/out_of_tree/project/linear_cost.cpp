// A cost plugin written outside the mppi source tree: q(x) = gain * |x_0 - goal_x|.
#include <cmath>

#include "mppi/cost.hpp"

namespace oot {

class LinearCost final : public mppi::Cost {
 public:
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>& u,
                    float* out, int stride) const override {
    (void)u;
    const float g = static_cast<float>(reference().goal.position[0]);
    for (int t = 0; t < x.steps; ++t) {
      const float* x0 = x.at(t, 0);
      float* o = out + t * stride;
      for (int l = 0; l < x.lanes; ++l) o[l] = gain_ * std::fabs(x0[l] - g);
    }
  }

 protected:
  void on_declare_parameters(mppi::ParameterDeclarer& p) override {
    p.add("gain", &gain_, 1.0f).at_least(0.0).unit("1/m").describe("weight of the distance in x");
  }
  bool on_validate(std::string* error) const override {
    if (!std::isfinite(gain_)) {
      *error = "gain must be finite";
      return false;
    }
    return true;
  }

 private:
  float gain_ = 1.0f;
};

}  // namespace oot

MPPI_EXPORT_PLUGIN(oot::LinearCost, kCost, oot_linear_cost, "0.3.0",
                   "out-of-tree test cost: gain times the distance to the goal along x");
