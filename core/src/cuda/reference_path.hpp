// reference_path.hpp - Reference::path on the device (DeviceBatch::path): a
// buffer of `capacity` poses of 4 floats (x, y, z, yaw), refreshed from
// pinned staging by one asynchronous copy before the replay after the path
// changed (Reference::path_version).
#pragma once

#include <cuda_runtime.h>

#include <cstdint>
#include <string>

#include "cuda/device_buffer.hpp"
#include "mppi/types.hpp"

namespace mppi::cuda_backend {

class DevicePath {
 public:
  static constexpr int kFloatsPerPose = 4;  ///< x, y, z, yaw

  /// Room for `capacity` poses (0: no device path).
  bool create(int capacity, const std::string& sizes, std::string* error);
  /// The device buffer (null without one) and its capacity in poses.
  const float* device() const { return device_.get(); }
  int capacity() const { return capacity_; }
  /// When ref's path differs from the one staged (another path_version, or
  /// the first call), writes its first min(path_size, capacity) poses into
  /// the staging buffer and marks them for upload(). Returns the number of
  /// poses on the device once that upload has run (the reference's
  /// path_size for the device). No allocation.
  int stage(const Reference& ref);
  /// The staged poses host to device on `stream`, if any are pending.
  void upload(cudaStream_t stream);
  /// Paths staged so far that were longer than the capacity.
  std::uint64_t truncated() const { return truncated_; }

 private:
  int capacity_ = 0;
  DeviceBuffer<float> device_;
  PinnedBuffer<float> staging_;
  bool staged_any_ = false;
  std::uint64_t version_ = 0;  // path_version of the staged path
  int size_ = 0;               // its poses on the device
  bool pending_ = false;
  std::uint64_t truncated_ = 0;
};

}  // namespace mppi::cuda_backend
