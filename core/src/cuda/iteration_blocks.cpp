#include "cuda/iteration_blocks.hpp"

#include <cstring>

namespace mppi::cuda_backend {

bool RefreshBlock::create(int iterations, std::vector<CudaPart*> parts, const std::string& sizes,
                          std::string* error) {
  iterations_ = iterations;
  // I + 1 iteration blocks: the last one is the next replay's first update.
  layout_ = CudaRefreshLayout(sizeof(IterationBlock) * (iterations + 1), std::move(parts));
  if (!device_.allocate(layout_.bytes(), "the refresh block (iteration blocks, plugin values)", sizes, error) ||
      !host_.allocate_mapped(layout_.bytes(), "the refresh block", sizes, error))
    return false;
  std::memset(host_.get(), 0, layout_.bytes());
  return true;
}

void RefreshBlock::write_iterations(std::uint64_t first_iteration, std::uint64_t seed, const float* x0, int nx,
                                    const DeviceReference& reference) {
  IterationBlock* h = reinterpret_cast<IterationBlock*>(host_.get());
  for (int it = 0; it < iterations_; ++it) {
    IterationBlock& b = h[it];
    b.iteration = first_iteration + static_cast<std::uint64_t>(it);
    b.seed = seed;
    std::memcpy(b.x0, x0, sizeof(float) * nx);
    b.reference = reference;
  }
  h[iterations_] = h[0];
  h[iterations_].iteration = first_iteration + static_cast<std::uint64_t>(iterations_);
}

bool OutputBlock::create(int T, int nu, const CudaCheck& check, std::string* error) {
  bytes_ = kDiagBytes + sizeof(float) * static_cast<std::size_t>(T) * nu;
  return device_.allocate(bytes_, "output block", check.sizes(), error) &&
         host_.allocate_mapped(bytes_, "output block", check.sizes(), error) &&
         check(cudaMemset(device_.get(), 0, sizeof(DeviceDiag)), "clearing diagnostics", error);
}

}  // namespace mppi::cuda_backend
