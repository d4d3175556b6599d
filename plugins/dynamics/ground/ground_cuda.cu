// GPU half of the ground dynamics: the box projection (one thread per (step,
// rollout)) and the rollout (one thread per rollout, the state in
// registers). Both call the functions of mppi/ground/models.hpp that the CPU
// path calls (ground::clampf, ground::step_lane, ground::apply_in_flight)
// with the same constants (ground::make_step_constants, on the host); this
// file is compiled with --fmad=false, so the results are bit-identical to the
// CPU's. The commands in flight (command_delay) reach the kernel through this
// part's refresh slice, rewritten before every replay.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>

#include "ground_dynamics.hpp"

namespace mppi::plugins {

namespace {

__global__ void ground_clamp(DeviceBatch b, ground::ModelParams P, float* __restrict__ v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float* vt = v + static_cast<long long>(t) * P.channels * s + k;
  for (int j = 0; j < P.channels; ++j) vt[j * s] = ground::clampf(vt[j * s], P.lo[j], P.hi[j]);
}

__global__ void __launch_bounds__(128) ground_rollout(DeviceBatch b, ground::ModelParams P, ground::StepConstants C,
                                                      const float* __restrict__ in_flight,
                                                      const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long S = b.stride;
  const int nx = b.nx, m = P.channels;
  const int ns = ground::kPoseDim + (P.velocity_states ? m : 0);
  const float* x0 = b.iter->x0;
  float s[ground::kMaxStateDim];
  for (int i = 0; i < ns; ++i) s[i] = x0[i];
  for (int i = 0; i < nx; ++i) x[i * S + k] = x0[i];
  if (P.delay_flag >= 0 && x0[P.delay_flag] > 0.5f) ground::apply_in_flight(P, C, s, in_flight);
  float u[ground::kMaxChannels];
  for (int t = 0; t < b.horizon; ++t) {
    const float* vt = v + static_cast<long long>(t) * m * S + k;
    for (int j = 0; j < m; ++j) u[j] = __ldg(vt + j * S);
    ground::step_lane(P, C, s, u);
    float* xt = x + static_cast<long long>(t + 1) * nx * S + k;
    for (int i = 0; i < ns; ++i) xt[i * S] = s[i];
    if (P.delay_flag >= 0) xt[P.delay_flag * S] = 0.f;
  }
}

}  // namespace

class GroundCuda final : public DynamicsCuda {
 public:
  explicit GroundCuda(const GroundDynamics* d) : d_(d) {}

  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (b.nx != d_->nx() || b.nu != d_->nu()) {
      *error = std::string(d_->plugin_name()) + ": the kernels need nx = " + std::to_string(d_->nx()) +
               " and nu = " + std::to_string(d_->nu()) + ", the batch has nx = " + std::to_string(b.nx) +
               " and nu = " + std::to_string(b.nu);
      return false;
    }
    if (refresh_bytes() > 0 && (!host_ || !device_)) {
      *error = std::string(d_->plugin_name()) +
               ": no refresh slice bound for the commands in flight (command_delay > 0; the driver must "
               "bind_refresh() before prepare())";
      return false;
    }
    before_replay(nullptr);
    return true;
  }
  // The commands in flight change every cycle (Dynamics::observe()): written
  // to the host slice before each replay, read by the rollout kernel from the
  // device slice (the refresh contract, mppi/cuda.hpp).
  std::size_t refresh_bytes() const override {
    return static_cast<std::size_t>(d_->delay_steps()) * d_->nu() * sizeof(float);
  }
  void bind_refresh(void* host, const void* device) override {
    host_ = static_cast<float*>(host);
    device_ = static_cast<const float*>(device);
  }
  void before_replay(CudaStream) override {
    if (host_) std::memcpy(host_, d_->in_flight(), refresh_bytes());
  }
  void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    ground_clamp<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, d_->model_params(), v);
  }
  void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) override {
    const ground::ModelParams& P = d_->model_params();
    const ground::StepConstants C = ground::make_step_constants(P, b.dt, d_->time_constant());
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    ground_rollout<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, P, C, device_, v, x);
  }

 private:
  const GroundDynamics* d_;
  float* host_ = nullptr;            // the refresh slice: host
  const float* device_ = nullptr;    // and device
};

DynamicsCuda* GroundDynamics::cuda() {
  if (!cuda_) cuda_ = std::make_unique<GroundCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
