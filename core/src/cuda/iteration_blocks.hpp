// iteration_blocks.hpp - the two host <-> device blocks of a replay.
//  * RefreshBlock: what the device reads that changes per replay - the
//    core's IterationBlocks (one per update, plus the next replay's first for
//    the noise drawn ahead), then every part's refresh slice
//    (mppi::CudaRefreshLayout) - in mapped pinned host memory, written before
//    the replay, and in device memory, copied once per replay by the first
//    kernel or by one captured copy.
//  * OutputBlock: what the host reads back - the device diagnostics, then the
//    nominal sequence - written by the finish kernel into mapped pinned
//    memory (or copied there by a captured copy where the device cannot map
//    host memory): the replay's only host round trip.
#pragma once

#include <cuda_runtime.h>

#include <cstdint>
#include <string>
#include <vector>

#include "cuda/cuda_check.hpp"
#include "cuda/device_buffer.hpp"
#include "cuda/kernels/types.hpp"
#include "mppi/cuda.hpp"
#include "mppi/cuda_refresh.hpp"

namespace mppi::cuda_backend {

class RefreshBlock {
 public:
  /// Lays out `iterations` + 1 IterationBlocks and the parts' slices (parts
  /// in the order bind() will use) and allocates both copies (host zeroed).
  bool create(int iterations, std::vector<CudaPart*> parts, const std::string& sizes, std::string* error);
  /// Every part's bind_refresh() with its slices (before prepare() and before
  /// every before_replay()).
  void bind() const { layout_.bind(host_.get(), device_.get()); }
  /// Writes the IterationBlocks of one replay: update `it` gets noise counter
  /// first_iteration + it, all get seed, x0 and the reference; the extra last
  /// block is the next replay's first update (its noise may be drawn ahead).
  void write_iterations(std::uint64_t first_iteration, std::uint64_t seed, const float* x0, int nx,
                        const DeviceReference& reference);

  const IterationBlock* device_iterations() const { return reinterpret_cast<const IterationBlock*>(device_.get()); }
  char* device() const { return device_.get(); }
  const char* host() const { return host_.get(); }
  /// The device address of the mapped host block (null: not mapped).
  const void* mapped() const { return host_.device(); }
  std::size_t bytes() const { return layout_.bytes(); }
  /// The whole block host to device on `stream` (a copy node when captured).
  void enqueue_copy(cudaStream_t stream) const {
    cudaMemcpyAsync(device_.get(), host_.get(), layout_.bytes(), cudaMemcpyHostToDevice, stream);
  }

 private:
  int iterations_ = 1;
  CudaRefreshLayout layout_;
  DeviceBuffer<char> device_;
  PinnedBuffer<char> host_;
};

class OutputBlock {
 public:
  /// Device and mapped pinned memory for the diagnostics and T x nu controls;
  /// the device diagnostics cleared.
  bool create(int T, int nu, const CudaCheck& check, std::string* error);

  DeviceDiag* device_diag() const { return reinterpret_cast<DeviceDiag*>(device_.get()); }
  float* device_u() const { return reinterpret_cast<float*>(device_.get() + kDiagBytes); }
  const DeviceDiag& host_diag() const { return *reinterpret_cast<const DeviceDiag*>(host_.get()); }
  float* host_u() const { return reinterpret_cast<float*>(host_.get() + kDiagBytes); }
  /// The device address of the mapped host block, for the finish kernel to
  /// write (null: not mapped, enqueue_copy() moves it).
  char* mapped() const { return host_.device(); }
  /// Device to host copy of the whole block (only where it is not mapped).
  void enqueue_copy(cudaStream_t stream) const {
    if (!host_.device()) cudaMemcpyAsync(host_.get(), device_.get(), bytes_, cudaMemcpyDeviceToHost, stream);
  }

 private:
  std::size_t bytes_ = 0;
  DeviceBuffer<char> device_;
  PinnedBuffer<char> host_;
};

}  // namespace mppi::cuda_backend
