// GPU half of the ground dynamics: the box projection (one thread per (step,
// rollout)) and the rollout (one thread per rollout, the state in
// registers, one instantiation per model). Both call the functions of mppi/ground/models.hpp that the CPU
// path calls (ground::clampf, ground::step_model, ground::apply_in_flight)
// with the same constants (ground::make_step_constants, on the host); this
// file is compiled with --fmad=false, so the results are bit-identical to the
// CPU's. The commands in flight (command_delay) reach the kernel through this
// part's refresh slice, rewritten before every replay; the speed limit comes
// with the reference in the core's iteration block.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>

#include "ground_dynamics.hpp"

namespace mppi::plugins {

namespace {

// The reference's speed limit (read at replay time from the iteration block)
// scales the velocity bounds as GroundDynamics::project_controls() does.
__global__ void ground_clamp(DeviceBatch b, ground::ModelParams P, float* __restrict__ v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  const float f = ground::speed_factor(P, b.iter->reference.speed_limit);
  const long long s = b.stride;
  float* vt = v + static_cast<long long>(t) * P.channels * s + k;
  for (int j = 0; j < P.channels; ++j) {
    float lo, hi;
    ground::limited_bounds(P, j, f, &lo, &hi);
    vt[j * s] = ground::clampf(vt[j * s], lo, hi);
  }
}

// One thread per rollout, the state in registers: the model and whether the
// reached velocities are states are template arguments (ground::step_model,
// the function ground::step_lane dispatches to), and the commands of the next
// kAhead steps are loaded while the current kAhead steps are computed, so the
// loads' latency overlaps the steps instead of adding to them.
template <int M, bool VS>
__global__ void __launch_bounds__(64) ground_rollout(DeviceBatch b, ground::ModelParams P, ground::StepConstants C,
                                                     const float* __restrict__ in_flight,
                                                     const float* __restrict__ v, float* __restrict__ x) {
  constexpr bool kThird = M == ground::kOmni;  // the only model with a third channel
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long S = b.stride;
  const int nx = b.nx, m = P.channels, T = b.horizon;
  const float* x0 = b.iter->x0;
  for (int i = 0; i < nx; ++i) x[i * S + k] = x0[i];
  float px = x0[0], py = x0[1], th = x0[2];
  float v0 = VS ? x0[ground::kPoseDim] : 0.f, v1 = VS ? x0[ground::kPoseDim + 1] : 0.f;
  float v2 = VS && kThird ? x0[ground::kPoseDim + 2] : 0.f;
  if (P.delay_flag >= 0 && x0[P.delay_flag] > 0.5f) {
    float s[ground::kMaxStateDim] = {px, py, th, v0, v1, v2, 0.f};
    ground::apply_in_flight(P, C, s, in_flight);
    px = s[0], py = s[1], th = s[2];
    if (VS) v0 = s[ground::kPoseDim], v1 = s[ground::kPoseDim + 1];
    if (VS && kThird) v2 = s[ground::kPoseDim + 2];
  }
  if (T <= 0) return;
  // The commands of the next kAhead steps are in flight while the current
  // kAhead steps are computed (registers: every index below is a constant).
  constexpr int kAhead = 4;
  const long long step_stride = static_cast<long long>(m) * S;
  float q0[kAhead], q1[kAhead], q2[kAhead];
#pragma unroll
  for (int d = 0; d < kAhead; ++d) {
    const float* vt = v + d * step_stride + k;
    const bool in = d < T;
    q0[d] = in ? __ldg(vt) : 0.f;
    q1[d] = in ? __ldg(vt + S) : 0.f;
    q2[d] = in && kThird ? __ldg(vt + 2 * S) : 0.f;
  }
  for (int base = 0; base < T; base += kAhead) {
    float c0[kAhead], c1[kAhead], c2[kAhead];
#pragma unroll
    for (int d = 0; d < kAhead; ++d) {
      c0[d] = q0[d], c1[d] = q1[d], c2[d] = q2[d];
      const int t = base + kAhead + d;
      if (t < T) {
        const float* vt = v + t * step_stride + k;
        q0[d] = __ldg(vt);
        q1[d] = __ldg(vt + S);
        if (kThird) q2[d] = __ldg(vt + 2 * S);
      }
    }
#pragma unroll
    for (int d = 0; d < kAhead; ++d) {
      const int t = base + d;
      if (t >= T) break;
      ground::step_model<M, VS>(P, C, px, py, th, v0, v1, v2, c0[d], c1[d], c2[d]);
      float* xt = x + static_cast<long long>(t + 1) * nx * S + k;
      xt[0] = px;
      xt[S] = py;
      xt[2 * S] = th;
      if (VS) {
        xt[ground::kPoseDim * S] = v0;
        xt[(ground::kPoseDim + 1) * S] = v1;
        if (kThird) xt[(ground::kPoseDim + 2) * S] = v2;
      }
      if (P.delay_flag >= 0) xt[P.delay_flag * S] = 0.f;
    }
  }
}

template <int M>
void launch_rollout(const DeviceBatch& b, const ground::ModelParams& P, const ground::StepConstants& C,
                    const float* in_flight, const float* v, float* x, cudaStream_t stream) {
  const int threads = 64, blocks = (b.rollouts + threads - 1) / threads;
  if (P.velocity_states)
    ground_rollout<M, true><<<blocks, threads, 0, stream>>>(b, P, C, in_flight, v, x);
  else
    ground_rollout<M, false><<<blocks, threads, 0, stream>>>(b, P, C, in_flight, v, x);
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
    const auto st = static_cast<cudaStream_t>(stream);
    switch (P.model) {
      case ground::kOmni: launch_rollout<ground::kOmni>(b, P, C, device_, v, x, st); break;
      case ground::kAckermann: launch_rollout<ground::kAckermann>(b, P, C, device_, v, x, st); break;
      case ground::kWheels: launch_rollout<ground::kWheels>(b, P, C, device_, v, x, st); break;
      default: launch_rollout<ground::kDiffDrive>(b, P, C, device_, v, x, st); break;
    }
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
