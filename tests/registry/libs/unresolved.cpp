// References a function that no library defines: links (undefined symbols
// allowed) but dlopen(RTLD_NOW) must fail.
#include "test_plugins.hpp"

extern "C" float mppi_test_function_that_does_not_exist(float);

namespace {
class UnresolvedCost : public mppi_test::ConstantCost {
 public:
  void running_cost(const mppi::BatchView<const float>& x, const mppi::BatchView<const float>&,
                    float* out, int stride) const override {
    for (int t = 0; t < x.steps; ++t)
      for (int l = 0; l < x.lanes; ++l)
        out[t * stride + l] = mppi_test_function_that_does_not_exist(value_);
  }
};
}  // namespace

MPPI_EXPORT_PLUGIN(UnresolvedCost, kCost, reg_unresolved, "1.0.0", "unresolved symbol test");
