// cuda_device.hpp - the skip rule of the GPU tests: without a usable CUDA
// device a test is skipped with the visible reason (never a silent pass).
#pragma once

#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <string>

namespace mppi_test {

/// "" when a CUDA device is usable, else why not.
inline std::string device_problem() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess) return cudaGetErrorString(e);
  if (n == 0) return "no device found";
  return "";
}

}  // namespace mppi_test

#define REQUIRE_DEVICE()                                                \
  do {                                                                  \
    const std::string why_ = ::mppi_test::device_problem();             \
    if (!why_.empty()) GTEST_SKIP() << "no CUDA device: " << why_;      \
  } while (0)
