// GPU half of the ground dynamics: the box projection (one thread per (step,
// rollout)) and the rollout (one thread per rollout, the state in
// registers, one instantiation per model); and the fused path: projection,
// rollout and the pipeline's costs (ground critics, obstacles: their device
// headers compiled in) in one kernel. Both call the functions of mppi/ground/models.hpp that the CPU
// path calls (ground::clampf, ground::step_model, ground::apply_in_flight)
// with the same constants (ground::make_step_constants, on the host); this
// file is compiled with --fmad=false, so the results are bit-identical to the
// CPU's. The commands in flight (command_delay) reach the kernel through this
// part's refresh slice, rewritten before every replay; the speed limit comes
// with the reference in the core's iteration block.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>
#include <string>

#include "ground_critics_device.cuh"
#include "ground_dynamics.hpp"
#include "obstacles_device.cuh"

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

// The rollout of lane k, the state in registers: the model and whether the
// reached velocities are states are template arguments (ground::step_model,
// the function ground::step_lane dispatches to), and the commands of the
// next kAhead steps are loaded while the current kAhead steps are computed,
// so the loads' latency overlaps the steps instead of adding to them.
// kProject: the box projection of ground_clamp() applied to each command as
// it is used and written back to v (the fused kernel; v is then read and
// written by this kernel, so it is not loaded through the read-only cache).
template <int M, bool VS, bool kProject>
__device__ __forceinline__ void rollout_lane(const DeviceBatch& b, const ground::ModelParams& P,
                                             const ground::StepConstants& C, const float* in_flight, float* v,
                                             float* x, int k) {
  constexpr bool kThird = M == ground::kOmni;  // the only model with a third channel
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
  // The projection's bounds under the reference's speed limit (as ground_clamp()).
  float f = 1.f, lo0 = 0.f, hi0 = 0.f, lo1 = 0.f, hi1 = 0.f, lo2 = 0.f, hi2 = 0.f;
  if (kProject) {
    f = ground::speed_factor(P, b.iter->reference.speed_limit);
    ground::limited_bounds(P, 0, f, &lo0, &hi0);
    ground::limited_bounds(P, 1, f, &lo1, &hi1);
    if (kThird) ground::limited_bounds(P, 2, f, &lo2, &hi2);
  }
  auto load = [](const float* p) { return kProject ? *p : __ldg(p); };
  // The commands of the next kAhead steps are in flight while the current
  // kAhead steps are computed (registers: every index below is a constant).
  constexpr int kAhead = 4;
  const long long step_stride = static_cast<long long>(m) * S;
  float q0[kAhead], q1[kAhead], q2[kAhead];
#pragma unroll
  for (int d = 0; d < kAhead; ++d) {
    const float* vt = v + d * step_stride + k;
    const bool in = d < T;
    q0[d] = in ? load(vt) : 0.f;
    q1[d] = in ? load(vt + S) : 0.f;
    q2[d] = in && kThird ? load(vt + 2 * S) : 0.f;
  }
  for (int base = 0; base < T; base += kAhead) {
    float c0[kAhead], c1[kAhead], c2[kAhead];
#pragma unroll
    for (int d = 0; d < kAhead; ++d) {
      c0[d] = q0[d], c1[d] = q1[d], c2[d] = q2[d];
      const int t = base + kAhead + d;
      if (t < T) {
        const float* vt = v + t * step_stride + k;
        q0[d] = load(vt);
        q1[d] = load(vt + S);
        if (kThird) q2[d] = load(vt + 2 * S);
      }
    }
#pragma unroll
    for (int d = 0; d < kAhead; ++d) {
      const int t = base + d;
      if (t >= T) break;
      if (kProject) {
        float* vt = v + t * step_stride + k;
        c0[d] = ground::clampf(c0[d], lo0, hi0);
        c1[d] = ground::clampf(c1[d], lo1, hi1);
        vt[0] = c0[d];
        vt[S] = c1[d];
        if (kThird) {
          c2[d] = ground::clampf(c2[d], lo2, hi2);
          vt[2 * S] = c2[d];
        }
        for (int j = kThird ? 3 : 2; j < m; ++j) {
          float lo, hi;
          ground::limited_bounds(P, j, f, &lo, &hi);
          vt[j * S] = ground::clampf(vt[j * S], lo, hi);
        }
      }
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

// One thread per rollout (rollout_lane()).
template <int M, bool VS>
__global__ void __launch_bounds__(64) ground_rollout(DeviceBatch b, ground::ModelParams P, ground::StepConstants C,
                                                     const float* __restrict__ in_flight,
                                                     const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  rollout_lane<M, VS, false>(b, P, C, in_flight, const_cast<float*>(v), x, k);
}

// The costs a fused rollout evaluates, as kernel arguments (frozen at capture).
enum FusedKind : int { kFusedCritic = 0, kFusedObstacles = 1 };
struct FusedTerm {
  int kind;
  double weight;
  const void* params;                 // device: CriticParams or ObstacleParams
  costmap2d::DeviceCostmapView map;   // kFusedObstacles: the cost's device costmap
};
struct FusedTerms {
  int count;
  FusedTerm term[kMaxFusedCosts];
};

constexpr int kFusedThreads = 256;  // block of the fused rollout: lanes x slots

// Clamp, rollout and costs in one kernel. Block: blockDim.x rollouts
// (threadIdx.x) x blockDim.y time slots (threadIdx.y). Slot 0 projects and
// rolls out its rollout (rollout_lane(), the states to x); then the whole
// block scores the block's rollouts with each cost in turn: the functions the
// costs' own kernels call (critic_block(), obstacles_block()), on the same
// block shape, so the step costs get the same doubles in the same order as
// the separate kernels give them.
template <int M, bool VS>
__global__ void __launch_bounds__(kFusedThreads, 2)
    ground_rollout_costs(DeviceBatch b, ground::ModelParams P, ground::StepConstants C,
                         const float* __restrict__ in_flight, float* v, float* x, FusedTerms terms, double* step,
                         double* terminal) {
  __shared__ float part[kFusedThreads];
  __shared__ float table[2 * 2 * 256];
  __shared__ int first_hit[kFusedThreads];
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < b.rollouts) {
    // The costs add into zeroed step and terminal costs.
    for (int t = threadIdx.y; t < b.horizon; t += blockDim.y)
      step[static_cast<long long>(t) * b.stride + k] = 0.0;
    if (threadIdx.y == 0) terminal[k] = 0.0;
    if (threadIdx.y == 0) rollout_lane<M, VS, true>(b, P, C, in_flight, v, x, k);
  }
  for (int c = 0; c < terms.count; ++c) {
    __syncthreads();  // the zeroing and the states (first), or the previous cost's shared memory
    const FusedTerm& f = terms.term[c];
    if (f.kind == kFusedObstacles)
      obstacles::obstacles_block(b, f.map, static_cast<const obstacles::ObstacleParams*>(f.params), x, f.weight,
                                 step, obstacles::ObstaclesShared{table, part, first_hit});
    else
      ground::critic_block(b, static_cast<const ground::CriticParams*>(f.params), x, v, f.weight, step, part);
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

// Blocks of the fused rollout resident on the device at once (0: unknown).
template <int M>
int fused_capacity(const ground::ModelParams& P) {
  int per_sm = 0, sms = 0, dev = 0;
  const cudaError_t e =
      P.velocity_states
          ? cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, ground_rollout_costs<M, true>, kFusedThreads, 0)
          : cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, ground_rollout_costs<M, false>, kFusedThreads, 0);
  if (e != cudaSuccess || cudaGetDevice(&dev) != cudaSuccess ||
      cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, dev) != cudaSuccess) {
    cudaGetLastError();
    return 0;
  }
  return per_sm * sms;
}

// Rollouts per block of the fused rollout: 16 (x 16 slots, the cost kernels'
// shape), more (fewer slots) where 16 would not let every block be resident
// at once: the rollout phase is one chain per rollout, and a second wave of
// blocks would repeat it.
int fused_lanes(int rollouts, int capacity) {
  int lanes = 16;
  while (lanes < 64 && capacity > 0 && (rollouts + lanes - 1) / lanes > capacity) lanes *= 2;
  return lanes;
}

template <int M>
void launch_rollout_costs(const DeviceBatch& b, const ground::ModelParams& P, const ground::StepConstants& C,
                          const float* in_flight, float* v, float* x, const FusedTerms& terms, double* step,
                          double* terminal, int lanes, cudaStream_t stream) {
  const dim3 block(lanes, kFusedThreads / lanes);
  const int blocks = (b.rollouts + lanes - 1) / lanes;
  if (P.velocity_states)
    ground_rollout_costs<M, true><<<blocks, block, 0, stream>>>(b, P, C, in_flight, v, x, terms, step, terminal);
  else
    ground_rollout_costs<M, false><<<blocks, block, 0, stream>>>(b, P, C, in_flight, v, x, terms, step, terminal);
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
    // The fused rollout's residency (a query, before any capture).
    const ground::ModelParams& P = d_->model_params();
    switch (P.model) {
      case ground::kOmni: fused_capacity_ = fused_capacity<ground::kOmni>(P); break;
      case ground::kAckermann: fused_capacity_ = fused_capacity<ground::kAckermann>(P); break;
      case ground::kWheels: fused_capacity_ = fused_capacity<ground::kWheels>(P); break;
      default: fused_capacity_ = fused_capacity<ground::kDiffDrive>(P); break;
    }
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

  // The ground critics and the obstacles cost, any number of each (up to
  // kMaxFusedCosts in all), known by their keys.
  bool can_fuse_costs(const FusedCostList& costs) const override {
    if (costs.count < 1 || costs.count > kMaxFusedCosts) return false;
    for (int c = 0; c < costs.count; ++c) {
      const FusedCost& f = costs.cost[c];
      if (!f.key || !f.params) return false;
      const std::string key(f.key);
      if (key == ground::kGroundCriticsFusedKey) continue;
      if (key != obstacles::kObstaclesFusedKey || !f.statics ||
          f.statics_bytes != sizeof(costmap2d::DeviceCostmapView))
        return false;
    }
    return true;
  }
  void enqueue_rollout_costs(const DeviceBatch& b, float* v, const FusedCostList& costs, float* x, double* step,
                             double* terminal, CudaStream stream) override {
    FusedTerms terms{};
    terms.count = costs.count;
    for (int c = 0; c < costs.count; ++c) {
      const FusedCost& f = costs.cost[c];
      FusedTerm& t = terms.term[c];
      t.weight = costs.weight[c];
      t.params = f.params;
      t.kind = std::string(f.key) == obstacles::kObstaclesFusedKey ? kFusedObstacles : kFusedCritic;
      if (t.kind == kFusedObstacles) std::memcpy(&t.map, f.statics, sizeof(t.map));
    }
    const ground::ModelParams& P = d_->model_params();
    const ground::StepConstants C = ground::make_step_constants(P, b.dt, d_->time_constant());
    const auto st = static_cast<cudaStream_t>(stream);
    const int lanes = fused_lanes(b.rollouts, fused_capacity_);
    switch (P.model) {
      case ground::kOmni:
        launch_rollout_costs<ground::kOmni>(b, P, C, device_, v, x, terms, step, terminal, lanes, st);
        break;
      case ground::kAckermann:
        launch_rollout_costs<ground::kAckermann>(b, P, C, device_, v, x, terms, step, terminal, lanes, st);
        break;
      case ground::kWheels:
        launch_rollout_costs<ground::kWheels>(b, P, C, device_, v, x, terms, step, terminal, lanes, st);
        break;
      default:
        launch_rollout_costs<ground::kDiffDrive>(b, P, C, device_, v, x, terms, step, terminal, lanes, st);
        break;
    }
  }

 private:
  const GroundDynamics* d_;
  float* host_ = nullptr;            // the refresh slice: host
  const float* device_ = nullptr;    // and device
  int fused_capacity_ = 0;           // blocks of the fused rollout resident at once (0: unknown)
};

DynamicsCuda* GroundDynamics::cuda() {
  if (!cuda_) cuda_ = std::make_unique<GroundCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
