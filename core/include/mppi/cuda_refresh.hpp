// mppi/cuda_refresh.hpp - the layout of a refresh block (the refresh
// contract of mppi::CudaPart, mppi/cuda.hpp). Header-only host code; it
// compiles without CUDA. The core's optimizer lays out its block with it, and
// so does any code that drives device halves without the core (tests).
//
//   std::vector<mppi::CudaPart*> parts = {dyn->cuda(), cost->cuda()};
//   mppi::CudaRefreshLayout layout(sizeof(mppi::IterationBlock), parts);
//   // allocate layout.bytes() of pinned host and of device memory, then
//   layout.bind(host, device);              // before prepare() and every before_replay()
//   for (auto* p : parts) p->before_replay(stream);
//   cudaMemcpyAsync(device, host, layout.bytes(), cudaMemcpyHostToDevice, stream);
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "mppi/cuda.hpp"

namespace mppi {

class CudaRefreshLayout {
 public:
  /// Slices start on multiples of this many bytes (and the block's size is one).
  static constexpr std::size_t kAlignment = 64;
  static constexpr std::size_t kNoSlice = static_cast<std::size_t>(-1);
  static constexpr std::size_t align(std::size_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; }

  CudaRefreshLayout() = default;
  /// `head_bytes` of the driver's own values first (the core: its
  /// IterationBlocks), then one slice per part of parts[i]->refresh_bytes()
  /// bytes (none for a part that returns 0), in the order given. Parts may be
  /// null (no slice).
  CudaRefreshLayout(std::size_t head_bytes, std::vector<CudaPart*> parts) : parts_(std::move(parts)) {
    bytes_ = align(head_bytes);
    offsets_.reserve(parts_.size());
    for (CudaPart* p : parts_) {
      const std::size_t n = p ? p->refresh_bytes() : 0;
      offsets_.push_back(n > 0 ? bytes_ : kNoSlice);
      bytes_ += align(n);
    }
  }

  /// The whole block: head and slices, a multiple of kAlignment.
  std::size_t bytes() const { return bytes_; }
  std::size_t parts() const { return parts_.size(); }
  /// Part i as given.
  CudaPart* part(std::size_t i) const { return parts_[i]; }
  /// Offset of part i's slice from the start of the block, or kNoSlice.
  std::size_t offset(std::size_t i) const { return offsets_[i]; }

  /// Part i's slice within a block at `base` (null when it has none).
  void* slice(void* base, std::size_t i) const {
    return offsets_[i] == kNoSlice || base == nullptr ? nullptr : static_cast<char*>(base) + offsets_[i];
  }
  const void* slice(const void* base, std::size_t i) const {
    return offsets_[i] == kNoSlice || base == nullptr ? nullptr : static_cast<const char*>(base) + offsets_[i];
  }
  /// CudaPart::bind_refresh() on every part with its slices of the host and
  /// the device block (null, null for a part without a slice).
  void bind(void* host, const void* device) const {
    for (std::size_t i = 0; i < parts_.size(); ++i)
      if (parts_[i]) parts_[i]->bind_refresh(slice(host, i), slice(device, i));
  }

 private:
  std::vector<CudaPart*> parts_;
  std::vector<std::size_t> offsets_;
  std::size_t bytes_ = 0;
};

}  // namespace mppi
