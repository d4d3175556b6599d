// GPU half of the ground critics: kSlots threads per rollout score its T
// steps (the critics' scores are sums or means over the horizon, raised to
// cost_power) in critic_block() (ground_critics_device.cuh, which a fused
// rollout evaluates inline: fused()), with the formulas of ground_critics_math.hpp and the
// CriticParams of the cycle in this part's refresh slice (written in
// before_replay(), copied with the whole refresh block every replay).
// Compiled with --fmad=false: the same float operations as the CPU path.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>
#include <string>

#include "ground_critics.hpp"
#include "ground_critics_device.cuh"

namespace mppi::plugins {

namespace {

using namespace ground;

// Block: kLanes rollouts (threadIdx.x) x kSlots time slots (threadIdx.y);
// the body is critic_block() (ground_critics_device.cuh), which fused
// kernels call too.
constexpr int kLanes = 16, kSlots = 16;

__global__ void __launch_bounds__(kLanes* kSlots)
    ground_critic_kernel(DeviceBatch b, const CriticParams* __restrict__ Pd, const float* __restrict__ x,
                         const float* __restrict__ v, double weight, double* __restrict__ out) {
  __shared__ float part[kSlots * kLanes];
  critic_block(b, Pd, x, v, weight, out, part);
}

}  // namespace

class GroundCriticCuda final : public CostCuda {
 public:
  explicit GroundCriticCuda(const GroundCritic* c) : c_(c) {}
  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (!params_h_ || !params_d_) {
      *error = std::string(c_->critic_name()) + ": no refresh slice bound for the critic's values (refresh_bytes() = " +
               std::to_string(sizeof(CriticParams)) + "; the driver must bind_refresh() before prepare())";
      return false;
    }
    if (c_->P_.kind == kPathAlign && !b.path) {
      *error = "path_align reads the reference path on the device, but controller.reference_path_capacity is 0; "
               "set it to at least the path's length";
      return false;
    }
    const int need = (c_->P_.ix > c_->P_.iy ? c_->P_.ix : c_->P_.iy) + 1;
    if (b.nx < need) {
      *error = std::string(c_->critic_name()) + ": the device batch has " + std::to_string(b.nx) +
               " states but the pose layout reads element " + std::to_string(need - 1);
      return false;
    }
    before_replay(nullptr);
    return true;
  }
  std::size_t refresh_bytes() const override { return sizeof(CriticParams); }
  void bind_refresh(void* host, const void* device) override {
    params_h_ = static_cast<CriticParams*>(host);
    params_d_ = static_cast<const CriticParams*>(device);
  }
  void before_replay(CudaStream) override { std::memcpy(params_h_, &c_->P_, sizeof(CriticParams)); }
  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out,
                    double* terminal, CudaStream stream) override {
    (void)terminal;  // no critic has a terminal cost
    const int blocks = (b.rollouts + kLanes - 1) / kLanes;
    ground_critic_kernel<<<blocks, dim3(kLanes, kSlots), 0, static_cast<cudaStream_t>(stream)>>>(b, params_d_, x, v,
                                                                                               weight, out);
  }
  // Fusable: a dynamics that compiled ground_critics_device.cuh in evaluates
  // critic_block() in its rollout kernel, with the same parameters.
  FusedCost fused() const override {
    FusedCost f;
    f.key = kGroundCriticsFusedKey;
    f.params = params_d_;
    return f;
  }

 private:
  const GroundCritic* c_;
  CriticParams* params_h_ = nullptr;
  const CriticParams* params_d_ = nullptr;
};

CostCuda* GroundCritic::cuda() {
  if (!cuda_) cuda_ = std::make_unique<GroundCriticCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
