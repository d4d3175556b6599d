// Built with -fno-gnu-unique so that dlclose really unloads it.
#include "test_plugins.hpp"

namespace {
class LifetimeCost : public mppi_test::ConstantCost {
 public:
  LifetimeCost() : ConstantCost(7.f) {}
};
}  // namespace

MPPI_EXPORT_PLUGIN(LifetimeCost, kCost, reg_lifetime, "1.0.0", "object lifetime test");
