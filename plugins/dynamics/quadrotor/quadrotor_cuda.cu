// GPU half of the quadrotor dynamics: rollout (one thread per rollout, the
// state in registers, the next steps' controls loaded before they are needed,
// reciprocals instead of divisions) and the rotor-speed-space projection
// (one thread per (step, rollout)). Same model and order of operations as
// the CPU path (quadrotor_dynamics.cpp, euler_lanes); sin/cos are the
// device's fast ones (see quad_euler_rollout).
#include <cuda_runtime.h>

#include <cstring>
#include <memory>

#include "mppi/cuda_fused.cuh"
#include "navigation_device.cuh"  // mppi::quadrotor_navigation_device: the fused pair
#include "quadrotor_dynamics.hpp"

namespace mppi::plugins {

namespace {

// The kernels' constants, frozen into the graph: the parameters (RK4), what
// the hot loops derive from them (QuadrotorDynamics::constants(), shared
// with the CPU path) and the device address of the observer's external
// acceleration (3 floats in this part's refresh slice, rewritten per replay).
struct QuadConsts {
  quad::Params<float> P;
  QuadStepConstants step;
  QuadProjectionConstants proj;
  const float* ext;
};

// The chain of T dependent steps is the floor of this kernel: keep it short.
// Controls come in chunks of kChunk steps, the next chunk loaded while the
// current one is integrated (loads never wait on the chain); sin/cos use the
// special-function unit (__sincosf: ~1e-6 absolute error for the attitude
// angles, far below the noise), the Euler-rate division a fast reciprocal.
constexpr int kChunk = 8;

// The fused kernel holds fewer steps in flight (its cost and control terms
// need registers too; at the large K it is used for, occupancy hides latency).
constexpr int kFusedChunk = 4;

template <int C>
__device__ __forceinline__ void load_chunk(const float* __restrict__ vk, long long s, int t0, int T,
                                           float (&u)[C][4]) {
#pragma unroll
  for (int c = 0; c < C; ++c) {
    const int t = t0 + c;
    const float* vt = vk + static_cast<long long>(t < T ? t : T - 1) * 4 * s;
    u[c][0] = __ldg(vt);
    u[c][1] = __ldg(vt + s);
    u[c][2] = __ldg(vt + 2 * s);
    u[c][3] = __ldg(vt + 3 * s);
  }
}

// One explicit Euler step of the model on the state in registers (shared by
// the plain and the fused rollout, so both give the same floats).
__device__ __forceinline__ void euler_step(const QuadConsts& c, float dt, float ex, float ey, float ez,
                                           float (&x)[12], float uF, float utx, float uty, float utz) {
  const float phi = x[3], th = x[4], ps = x[5], p = x[9], q = x[10], r = x[11];
  float sf, cf, st, ct, ss, cs;
  __sincosf(phi, &sf, &cf);
  __sincosf(th, &st, &ct);
  __sincosf(ps, &ss, &cs);
  const float cf_safe = copysignf(fmaxf(fabsf(cf), 1e-4f), cf);
  const float dpsi = (ct * r - st * p) * __fdividef(1.f, cf_safe);
  const float dphi = ct * p + st * r;
  const float dth = q - sf * dpsi;
  const float am = uF * c.step.inv_m;
  const float ax = am * (cs * st + ct * sf * ss) + ex;
  const float ay = am * (ss * st - cs * ct * sf) + ey;
  const float az = (am * (cf * ct) - c.step.g) + ez;
  const float dp = (utx + c.step.jyz * q * r) * c.step.inv_jx;
  const float dq = (uty + c.step.jzx * r * p) * c.step.inv_jy;
  const float dr = (utz + c.step.jxy * p * q) * c.step.inv_jz;
  x[0] = x[0] + dt * x[6]; x[1] = x[1] + dt * x[7]; x[2] = x[2] + dt * x[8];
  x[3] = phi + dt * dphi; x[4] = th + dt * dth; x[5] = ps + dt * dpsi;
  x[6] = x[6] + dt * ax; x[7] = x[7] + dt * ay; x[8] = x[8] + dt * az;
  x[9] = p + dt * dp; x[10] = q + dt * dq; x[11] = r + dt * dr;
}

__device__ __forceinline__ void store_state(float* __restrict__ x, long long s, int t, int k, const float (&xs)[12]) {
  float* o = x + static_cast<long long>(t) * 12 * s + k;
#pragma unroll
  for (int i = 0; i < 12; ++i) o[i * s] = xs[i];
}

// (F, tau) -> squared rotor speeds, clamped, back (as QuadrotorDynamics::project_controls).
__device__ __forceinline__ void project4(const QuadConsts& c, float F0, float F1, float F2, float F3,
                                         float (&out)[4]) {
  const QuadProjectionConstants& k = c.proj;
  const float a = __fmul_rn(F0, k.inv_kf), bb = __fmul_rn(F1, k.inv_kfl), cc = __fmul_rn(F2, k.inv_kfl),
              d = __fmul_rn(F3, k.inv_kfm);
  const float s13 = __fmul_rn(0.5f, __fadd_rn(a, d)), s24 = __fmul_rn(0.5f, __fsub_rn(a, d));
  const float s1 = fminf(fmaxf(__fmul_rn(0.5f, __fsub_rn(s13, cc)), k.s_lo), k.s_hi);
  const float s3 = fminf(fmaxf(__fmul_rn(0.5f, __fadd_rn(s13, cc)), k.s_lo), k.s_hi);
  const float s2 = fminf(fmaxf(__fmul_rn(0.5f, __fadd_rn(s24, bb)), k.s_lo), k.s_hi);
  const float s4 = fminf(fmaxf(__fmul_rn(0.5f, __fsub_rn(s24, bb)), k.s_lo), k.s_hi);
  out[0] = __fmul_rn(k.kf, __fadd_rn(__fadd_rn(s1, s2), __fadd_rn(s3, s4)));
  out[1] = __fmul_rn(k.kfl, __fsub_rn(s2, s4));
  out[2] = __fmul_rn(k.kfl, __fsub_rn(s3, s1));
  out[3] = __fmul_rn(k.kfm, __fadd_rn(__fsub_rn(s1, s2), __fsub_rn(s3, s4)));
}

// The controls of rollout vk (= v + k) step by step: f(t, u) for t = 0 ..
// T-1 with u the four controls of step t, loaded C steps at a time, the next
// chunk in flight while f runs over the current one (loads never wait on the
// chain of dependent steps). Shared by the plain and the fused rollout.
template <int C, class F>
__device__ __forceinline__ void for_each_step(const float* vk, long long s, int T, F&& f) {
  float uc[C][4], un[C][4];
  load_chunk(vk, s, 0, T, uc);
  for (int t0 = 0; t0 < T; t0 += C) {
    if (t0 + C < T) load_chunk(vk, s, t0 + C, T, un);
#pragma unroll
    for (int ci = 0; ci < C; ++ci) {
      const int t = t0 + ci;
      if (t >= T) break;
      f(t, uc[ci]);
    }
#pragma unroll
    for (int ci = 0; ci < C; ++ci)
#pragma unroll
      for (int j = 0; j < 4; ++j) uc[ci][j] = un[ci][j];
  }
}

// This thread's rollout: its index, the batch stride, dt and the observer's
// external acceleration; x0 from the iteration block into registers. False
// for the threads past the last rollout.
struct Lane {
  int k;
  long long s;
  float dt, ex, ey, ez;
};
__device__ __forceinline__ bool start_lane(const DeviceBatch& b, const QuadConsts& c, Lane& l, float (&xs)[12]) {
  l.k = blockIdx.x * blockDim.x + threadIdx.x;
  if (l.k >= b.rollouts) return false;
  l.s = b.stride;
  l.dt = b.dt;
  l.ex = c.ext[0];
  l.ey = c.ext[1];
  l.ez = c.ext[2];
  const float* x0 = b.iter->x0;
#pragma unroll
  for (int i = 0; i < 12; ++i) xs[i] = x0[i];
  return true;
}

__global__ void __launch_bounds__(128) quad_euler_rollout(DeviceBatch b, QuadConsts c,
                                                          const float* __restrict__ v, float* __restrict__ x) {
  Lane l;
  float xs[12];
  if (!start_lane(b, c, l, xs)) return;
  store_state(x, l.s, 0, l.k, xs);
  for_each_step<kChunk>(v + l.k, l.s, b.horizon, [&](int t, const float (&u)[4]) {
    euler_step(c, l.dt, l.ex, l.ey, l.ez, xs, u[0], u[1], u[2], u[3]);
    store_state(x, l.s, t + 1, l.k, xs);
  });
}

// The fused path with quadrotor_navigation (docs/plugins.md, "Fused CUDA
// paths"): per rollout, per step: project the perturbed controls (written
// back: the core's update reads them), one Euler step, the navigation cost of
// the new state and the core's control terms, written as one double; states
// stored only for recorded rollouts (kStoreX). Same functions as the
// unfused kernels (project4, euler_step, nav_device::running_cost,
// fused::control_term), so the same numbers.
template <bool kStoreX>
__global__ void __launch_bounds__(128) quad_fused_rollout(DeviceBatch b, QuadConsts c, float* __restrict__ v,
                                                          nav_device::NavStatic st,
                                                          const quad::NavCostParams* __restrict__ Pd, double weight,
                                                          FusedControl fc, double* __restrict__ step,
                                                          double* __restrict__ term, float* __restrict__ x) {
  Lane l;
  float xs[12];
  if (!start_lane(b, c, l, xs)) return;
  const int k = l.k;
  const long long s = l.s;
  if (kStoreX) store_state(x, s, 0, k, xs);
  auto xa = [&](int i) { return xs[i]; };
  float* vk = v + k;
  for_each_step<kFusedChunk>(vk, s, b.horizon, [&](int t, const float (&uin)[4]) {
    float u[4];
    project4(c, uin[0], uin[1], uin[2], uin[3], u);
    float* vt = vk + static_cast<long long>(t) * 4 * s;
    vt[0] = u[0]; vt[s] = u[1]; vt[2 * s] = u[2]; vt[3 * s] = u[3];
    euler_step(c, l.dt, l.ex, l.ey, l.ez, xs, u[0], u[1], u[2], u[3]);
    if (kStoreX) store_state(x, s, t + 1, k, xs);
    const float o = nav_device::running_cost(b.map, *Pd, st, xa);
    const double ctl =
        fused::control_term(fc, t, 4, [&](int j) { return j == 0 ? u[0] : j == 1 ? u[1] : j == 2 ? u[2] : u[3]; });
    step[static_cast<long long>(t) * s + k] = __dadd_rn(weight * static_cast<double>(o), ctl);
  });
  term[k] = st.terminal_weight == 0.f ? 0.0
                                      : weight * static_cast<double>(nav_device::terminal_cost(*Pd, st, xa));
}

__global__ void quad_rk4_rollout(DeviceBatch b, QuadConsts c, const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float xs[quad::kStateDim], us[quad::kControlDim], xn[quad::kStateDim];
  for (int i = 0; i < quad::kStateDim; ++i) { xs[i] = b.iter->x0[i]; x[i * s + k] = xs[i]; }
  for (int t = 0; t < b.horizon; ++t) {
    for (int j = 0; j < quad::kControlDim; ++j) us[j] = v[(static_cast<long long>(t) * 4 + j) * s + k];
    quad::rk4_step(c.P, xs, us, b.dt, xn);
    for (int a = 0; a < 3; ++a) {  // as the CPU path: exact for a constant acceleration
      xn[quad::kX + a] += 0.5f * c.ext[a] * b.dt * b.dt;
      xn[quad::kVx + a] += c.ext[a] * b.dt;
    }
    for (int i = 0; i < quad::kStateDim; ++i) {
      xs[i] = xn[i];
      x[(static_cast<long long>(t + 1) * 12 + i) * s + k] = xn[i];
    }
  }
}

__global__ void quad_clamp(DeviceBatch b, QuadConsts c, float* __restrict__ v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float* F = v + static_cast<long long>(t) * 4 * s + k;
  float out[4];
  project4(c, F[0], F[s], F[2 * s], F[3 * s], out);
  F[0] = out[0];
  F[s] = out[1];
  F[2 * s] = out[2];
  F[3 * s] = out[3];
}

}  // namespace

class QuadrotorCuda final : public DynamicsCuda {
 public:
  explicit QuadrotorCuda(const QuadrotorDynamics* d) : d_(d) {}

  QuadConsts consts() const {
    QuadConsts c{};
    c.P = d_->params_f_;
    c.step = d_->constants().step;
    c.proj = d_->constants().projection;
    c.ext = ext_d_;
    return c;
  }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (b.nx != quad::kStateDim || b.nu != quad::kControlDim) {
      *error = "the quadrotor kernels need nx = 12 and nu = 4";
      return false;
    }
    if (!ext_h_ || !ext_d_) {
      *error = "quadrotor: no refresh slice bound for the observer's estimate (refresh_bytes() = 12; the driver "
               "must bind_refresh() before prepare())";
      return false;
    }
    before_replay(nullptr);
    return true;
  }
  // The observer's estimate changes between iterations: written to the host
  // slice of the refresh block before each replay, read by the kernels from
  // the device slice (the refresh contract, mppi/cuda.hpp).
  std::size_t refresh_bytes() const override { return 3 * sizeof(float); }
  void bind_refresh(void* host, const void* device) override {
    ext_h_ = static_cast<float*>(host);
    ext_d_ = static_cast<const float*>(device);
  }
  void before_replay(CudaStream) override {
    for (int i = 0; i < 3; ++i) ext_h_[i] = d_->ext_[i];
  }
  void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) override {
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    quad_clamp<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, consts(), v);
  }
  bool can_fuse(const FusedCost& cost) const override {
    return !d_->rk4_ && cost.key && std::strcmp(cost.key, nav_device::kNavFusedKey) == 0 && cost.params &&
           cost.statics && cost.statics_bytes == sizeof(nav_device::NavStatic);
  }
  void enqueue_fused_rollout(const DeviceBatch& b, float* v, const FusedCost& cost, double weight,
                             const FusedControl& control, double* step, double* terminal, float* x,
                             CudaStream stream) override {
    nav_device::NavStatic st;
    std::memcpy(&st, cost.statics, sizeof st);
    const auto* P = static_cast<const quad::NavCostParams*>(cost.params);
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    auto* cs = static_cast<cudaStream_t>(stream);
    if (x)
      quad_fused_rollout<true><<<blocks, threads, 0, cs>>>(b, consts(), v, st, P, weight, control, step, terminal, x);
    else
      quad_fused_rollout<false><<<blocks, threads, 0, cs>>>(b, consts(), v, st, P, weight, control, step, terminal,
                                                            nullptr);
  }
  void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) override {
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    if (d_->rk4_)
      quad_rk4_rollout<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, consts(), v, x);
    else
      quad_euler_rollout<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, consts(), v, x);
  }

 private:
  const QuadrotorDynamics* d_;
  float* ext_h_ = nullptr;        // the refresh slice: host
  const float* ext_d_ = nullptr;  // and device
};

DynamicsCuda* QuadrotorDynamics::cuda() {
  if (!cuda_) cuda_ = std::make_unique<QuadrotorCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
