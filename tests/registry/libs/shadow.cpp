// Built twice (two levels) with a different MPPI_TEST_SHADOW_VALUE.
#include "test_plugins.hpp"

namespace {
class ShadowCost : public mppi_test::ConstantCost {
 public:
  ShadowCost() : ConstantCost(MPPI_TEST_SHADOW_VALUE) {}
};
}  // namespace

MPPI_EXPORT_PLUGIN(ShadowCost, kCost, reg_shadow, MPPI_TEST_SHADOW_VERSION, "shadowing test");
