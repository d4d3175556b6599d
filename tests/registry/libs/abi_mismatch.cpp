// A manifest claiming the next ABI version; its factory must never run.
#include <cstdlib>

#include "test_plugins.hpp"

extern "C" __attribute__((visibility("default"))) mppi::Plugin* mppi_factory_reg_abi() {
  std::abort();  // the registry must refuse before calling this
}
MPPI_TEST_MANIFEST(mppi_manifest_reg_abi, ::mppi::kAbiVersion + 1, kCost, EIGEN_MAX_ALIGN_BYTES,
                   "reg_abi", "mppi_factory_reg_abi");
