#include "cuda/cuda_check.hpp"

#include <fmt/format.h>

namespace mppi::cuda_backend {

std::string cuda_msg(cudaError_t e) { return fmt::format("{} ({})", cudaGetErrorString(e), cudaGetErrorName(e)); }

bool CudaCheck::operator()(cudaError_t e, const char* stage, std::string* error) const {
  if (e == cudaSuccess) return true;
  cudaGetLastError();
  *error = fmt::format("backend 'cuda': {} failed ({}): {}", stage, sizes_, cuda_msg(e));
  return false;
}

bool CudaCheck::stage(cudaStream_t stream, bool validate, const std::string& stage, std::string* error) const {
  cudaError_t e = cudaPeekAtLastError();
  if (e == cudaSuccess && validate) e = cudaStreamSynchronize(stream);
  if (e == cudaSuccess) return true;
  cudaGetLastError();
  *error = fmt::format("backend 'cuda': stage '{}' failed ({}): {}", stage, sizes_, cuda_msg(e));
  return false;
}

}  // namespace mppi::cuda_backend
