// GPU half of the ground critics: kSlots threads per rollout score its T
// steps (the critics' scores are sums or means over the horizon, raised to
// cost_power), with the formulas of ground_critics_math.hpp and the
// CriticParams of the cycle in this part's refresh slice (written in
// before_replay(), copied with the whole refresh block every replay).
// Compiled with --fmad=false: the same float operations as the CPU path.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>
#include <string>

#include "ground_critics.hpp"

namespace mppi::plugins {

namespace {

using namespace ground;

struct Lane {
  const float* x;  // x + k: x_{t+1} element i at x[((t + 1) * nx + i) * s]
  const float* v;  // v + k: u_t element j at v[(t * nu + j) * s]
  long long s;
  int nx, nu;
  __device__ float X(int t, int i) const { return x[(static_cast<long long>(t + 1) * nx + i) * s]; }
  __device__ float V(int t, int j) const { return v[(static_cast<long long>(t) * nu + j) * s]; }
  __device__ float vel(const CriticParams& P, int a, int t) const {
    return P.vsrc[a] == kFromState ? X(t, P.vidx[a]) : P.vsrc[a] == kFromControl ? V(t, P.vidx[a]) : 0.f;
  }
  __device__ float yaw(const CriticParams& P, int t) const { return P.iyaw >= 0 ? X(t, P.iyaw) : 0.f; }
};

// Block: kLanes rollouts (threadIdx.x) x kSlots time slots (threadIdx.y). The
// per-step critics score kSlots steps of a rollout in parallel; a total that
// cost_power > 1 needs is summed by slot 0 in step order (the CPU's order, so
// the same float). path_follow (one terminal term) and path_align (a walk
// along the path) run in slot 0 alone.
constexpr int kLanes = 16, kSlots = 16;

__global__ void __launch_bounds__(kLanes* kSlots)
    ground_critic_kernel(DeviceBatch b, const CriticParams* __restrict__ Pd, const float* __restrict__ x,
                         const float* __restrict__ v, double weight, double* __restrict__ out) {
  __shared__ float part[kSlots][kLanes];
  const int k = blockIdx.x * kLanes + threadIdx.x;
  const CriticParams P = *Pd;
  const int T = b.horizon;
  if (T <= 0 || (P.gate == kGateHost && !P.active)) return;  // the same for the whole block
  const bool live = k < b.rollouts;
  const long long s = b.stride;
  const Lane L{x + (live ? k : 0), v + (live ? k : 0), s, b.nx, b.nu};
  const bool open = live && (P.gate != kGateLane || gate_open(P, L.X(0, P.ix), L.X(0, P.iy), L.yaw(P, 0)));
  double* o = out + k;
  if (P.kind == kPathFollow) {
    if (open && threadIdx.y == 0)
      o[static_cast<long long>(T - 1) * s] += weight * static_cast<double>(follow_terminal(P, L.X(T - 1, P.ix),
                                                                                           L.X(T - 1, P.iy)));
    return;
  }
  if (P.kind == kPathAlign) {
    if (!open || threadIdx.y != 0) return;
    const int n = P.path_size < b.iter->reference.path_size ? P.path_size : b.iter->reference.path_size;
    const int samples = align_samples(P, T);
    if (!b.path || n < 1 || P.path_start >= n || samples == 0) return;
    const float inv_s = 1.f / static_cast<float>(samples);
    float f = P.weight;
    for (int pass = P.power > 1 ? 0 : 1; pass < 2; ++pass) {
      AlignWalk w;
      align_begin(P, b.path, n, L.X(0, P.ix), L.X(0, P.iy), &w);
      float a = 0.f;
      for (int i = 1; i <= samples; ++i) {
        const int t = i * P.point_step;
        const float c = align_sample(P, b.path, n, L.X(t, P.ix), L.X(t, P.iy), L.yaw(P, t), inv_s, &w);
        if (pass == 0) a += c;
        else o[static_cast<long long>(t) * s] += weight * static_cast<double>(c * f);
      }
      if (pass == 0) f = power_factor(P.weight, P.power, a);
    }
    return;
  }
  const float inv_T = 1.f / static_cast<float>(T);
  auto term = [&](int t) {
    return step_term(P, L.X(t, P.ix), L.X(t, P.iy), L.yaw(P, t), L.vel(P, 0, t), L.vel(P, 1, t), L.vel(P, 2, t),
                     inv_T);
  };
  float f = P.weight;
  if (P.power > 1) {  // every thread of the block takes this branch (P is the block's)
    float total = 0.f;
    for (int base = 0; base < T; base += kSlots) {
      const int t = base + static_cast<int>(threadIdx.y);
      part[threadIdx.y][threadIdx.x] = open && t < T ? term(t) : 0.f;
      __syncthreads();
      if (threadIdx.y == 0)
        for (int j = 0; j < kSlots && base + j < T; ++j) total += part[j][threadIdx.x];
      __syncthreads();
    }
    if (threadIdx.y == 0) part[0][threadIdx.x] = power_factor(P.weight, P.power, total);
    __syncthreads();
    f = part[0][threadIdx.x];
  }
  if (!open) return;
  for (int t = static_cast<int>(threadIdx.y); t < T; t += kSlots)
    o[static_cast<long long>(t) * s] += weight * static_cast<double>(term(t) * f);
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
