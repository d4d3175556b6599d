// Two plugins of different kinds in one library.
#include "test_plugins.hpp"

namespace {
class GoodCost : public mppi_test::ConstantCost {
 public:
  GoodCost() : ConstantCost(3.f) {}
};
}  // namespace

MPPI_EXPORT_PLUGIN(GoodCost, kCost, reg_good_cost, "1.2.3", "constant cost for registry tests");
MPPI_EXPORT_PLUGIN(mppi_test::ZeroSampler, kSampler, reg_good_sampler, "0.9.0",
                   "zero sampler for registry tests");
