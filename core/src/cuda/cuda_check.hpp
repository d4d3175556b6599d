// cuda_check.hpp - the CUDA backend's error reports: one line naming the
// stage and the problem sizes ("backend 'cuda': <stage> failed (K=..., T=...):
// <error> (<name>)").
#pragma once

#include <cuda_runtime.h>

#include <string>
#include <utility>

namespace mppi::cuda_backend {

/// "<description> (<name>)" of a CUDA error.
std::string cuda_msg(cudaError_t e);

class CudaCheck {
 public:
  CudaCheck() = default;
  explicit CudaCheck(std::string sizes) : sizes_(std::move(sizes)) {}
  /// The problem sizes every message names, e.g. "K=2700 (stride 2720), T=150, nx=12, nu=4".
  const std::string& sizes() const { return sizes_; }
  /// True when e is cudaSuccess; otherwise clears the (non-sticky) error
  /// state and writes "backend 'cuda': <stage> failed (<sizes>): ..." to *error.
  bool operator()(cudaError_t e, const char* stage, std::string* error) const;
  /// After one stage of the validation pass: a launch error and, with
  /// `validate`, an execution error (waits for `stream`), reported as
  /// "backend 'cuda': stage '<stage>' failed (<sizes>): ...".
  bool stage(cudaStream_t stream, bool validate, const std::string& stage, std::string* error) const;

 private:
  std::string sizes_;
};

}  // namespace mppi::cuda_backend
