#include "cuda/reference_path.hpp"

#include <algorithm>

namespace mppi::cuda_backend {

bool DevicePath::create(int capacity, const std::string& sizes, std::string* error) {
  capacity_ = std::max(capacity, 0);
  if (capacity_ == 0) return true;
  const std::size_t n = static_cast<std::size_t>(capacity_) * kFloatsPerPose;
  return device_.allocate(n, "the reference path (reference_path_capacity x 4 floats)", sizes, error) &&
         staging_.allocate(n, "the reference path", sizes, error);
}

int DevicePath::stage(const Reference& ref) {
  const int given = ref.path ? std::max(ref.path_size, 0) : 0;
  if (staged_any_ && ref.path_version == version_) return size_;
  staged_any_ = true;
  version_ = ref.path_version;
  size_ = std::min(given, capacity_);
  if (given > capacity_) ++truncated_;
  float* h = staging_.get();
  for (int i = 0; i < size_; ++i) {
    const Pose& p = ref.path[i];
    float* o = h + static_cast<std::size_t>(i) * kFloatsPerPose;
    o[0] = static_cast<float>(p.position[0]);
    o[1] = static_cast<float>(p.position[1]);
    o[2] = static_cast<float>(p.position[2]);
    o[3] = static_cast<float>(p.yaw());
  }
  pending_ = size_ > 0;
  return size_;
}

void DevicePath::upload(cudaStream_t stream) {
  if (!pending_) return;
  cudaMemcpyAsync(device_.get(), staging_.get(), sizeof(float) * kFloatsPerPose * static_cast<std::size_t>(size_),
                  cudaMemcpyHostToDevice, stream);
  pending_ = false;
}

}  // namespace mppi::cuda_backend
