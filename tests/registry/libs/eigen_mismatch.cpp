// A manifest recording another Eigen alignment; its factory must never run.
#include <cstdlib>

#include "test_plugins.hpp"

extern "C" __attribute__((visibility("default"))) mppi::Plugin* mppi_factory_reg_eigen() {
  std::abort();
}
MPPI_TEST_MANIFEST(mppi_manifest_reg_eigen, ::mppi::kAbiVersion, kCost,
                   EIGEN_MAX_ALIGN_BYTES == 32 ? 16 : 32, "reg_eigen", "mppi_factory_reg_eigen");
