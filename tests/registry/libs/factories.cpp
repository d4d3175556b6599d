// Broken factories: one throws, one returns null, one is missing, one lies about the kind.
#include <stdexcept>

#include "test_plugins.hpp"

namespace {
class ThrowingCost : public mppi_test::ConstantCost {
 public:
  ThrowingCost() { throw std::runtime_error("constructor says no"); }
};
}  // namespace
MPPI_EXPORT_PLUGIN(ThrowingCost, kCost, reg_throws, "1.0.0", "constructor throws");

extern "C" __attribute__((visibility("default"))) mppi::Plugin* mppi_factory_reg_null() {
  return nullptr;
}
MPPI_TEST_MANIFEST(mppi_manifest_reg_null, ::mppi::kAbiVersion, kCost, EIGEN_MAX_ALIGN_BYTES,
                   "reg_null", "mppi_factory_reg_null");

MPPI_TEST_MANIFEST(mppi_manifest_reg_nofactory, ::mppi::kAbiVersion, kCost, EIGEN_MAX_ALIGN_BYTES,
                   "reg_nofactory", "mppi_factory_reg_nofactory_absent");

extern "C" __attribute__((visibility("default"))) mppi::Plugin* mppi_factory_reg_liar() {
  return new mppi_test::ZeroSampler();
}
MPPI_TEST_MANIFEST(mppi_manifest_reg_liar, ::mppi::kAbiVersion, kCost, EIGEN_MAX_ALIGN_BYTES,
                   "reg_liar", "mppi_factory_reg_liar");

// A manifest whose factory names a symbol of another library (libc's abort):
// the registry must not resolve it through the library's dependencies.
MPPI_TEST_MANIFEST(mppi_manifest_reg_foreign, ::mppi::kAbiVersion, kCost, EIGEN_MAX_ALIGN_BYTES,
                   "reg_foreign", "abort");
