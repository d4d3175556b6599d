#include "cuda/device_buffer.hpp"

#include <cuda_runtime.h>

#include <fmt/format.h>

#include "cuda/cuda_check.hpp"

namespace mppi::cuda_backend::detail {

bool device_allocate(void** p, std::size_t bytes, const char* what, const std::string& sizes, std::string* error) {
  *p = nullptr;
  const cudaError_t e = cudaMalloc(p, bytes);
  if (e == cudaSuccess) return true;
  cudaGetLastError();
  std::size_t free_b = 0, total_b = 0;
  cudaMemGetInfo(&free_b, &total_b);
  *p = nullptr;
  *error = fmt::format("backend 'cuda': cannot allocate {} ({:.1f} MB) for {}: {}; {:.0f} MB free on the "
                       "device; reduce controller.rollouts or controller.horizon",
                       what, bytes / 1e6, sizes, cuda_msg(e), free_b / 1e6);
  return false;
}

void device_release(void* p) { cudaFree(p); }

bool pinned_allocate(void** p, void** device, std::size_t bytes, const char* what, const std::string& sizes,
                     std::string* error) {
  *p = nullptr;
  if (device) {
    *device = nullptr;
    if (cudaHostAlloc(p, bytes, cudaHostAllocMapped) == cudaSuccess) {
      void* d = nullptr;
      if (cudaHostGetDevicePointer(&d, *p, 0) == cudaSuccess) *device = d;
      cudaGetLastError();
      return true;
    }
    *p = nullptr;
    cudaGetLastError();
  }
  const cudaError_t e = cudaMallocHost(p, bytes);
  if (e == cudaSuccess) return true;
  cudaGetLastError();
  *p = nullptr;
  *error = fmt::format("backend 'cuda': cannot allocate pinned host memory for {} ({}): {}", what, sizes,
                       cuda_msg(e));
  return false;
}

void pinned_release(void* p) { cudaFreeHost(p); }

}  // namespace mppi::cuda_backend::detail
