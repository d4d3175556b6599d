// GPU halves of the toy models: box projection and rollout kernels, one
// thread per rollout, the same float operations as the CPU step (no FMA
// contraction) so both backends integrate identically.
#include <cuda_runtime.h>

#include <cmath>
#include <memory>

#include "mppi/philox.hpp"
#include "toy_dynamics.hpp"

namespace mppi::plugins {

namespace {

struct Box {
  float lo[kMaxControlDim], hi[kMaxControlDim];
};

// v (T x nu x stride) clamped to the box, element-wise as Dynamics::project_controls.
__global__ void box_clamp_kernel(DeviceBatch b, Box box, float* __restrict__ v) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  for (int j = 0; j < b.nu; ++j) {
    float* p = v + (static_cast<long long>(t) * b.nu + j) * b.stride + k;
    *p = fminf(fmaxf(*p, box.lo[j]), box.hi[j]);
  }
}

void launch_box_clamp(const DeviceBatch& b, const Box& box, float* v, CudaStream stream) {
  const int threads = 128;
  const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
  box_clamp_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, box, v);
}

Box box_of(const Dynamics& d) {
  Box box{};
  d.control_bounds(box.lo, box.hi);
  return box;
}

template <int D>
__global__ void double_integrator_kernel(DeviceBatch b, const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  constexpr int nx = 2 * D;
  float xs[nx];
#pragma unroll
  for (int i = 0; i < nx; ++i) {
    xs[i] = b.iter->x0[i];
    x[i * s + k] = xs[i];
  }
  const float dt = b.dt;
  for (int t = 0; t < b.horizon; ++t) {
    const float* vt = v + static_cast<long long>(t) * D * s + k;
    float* xt = x + static_cast<long long>(t + 1) * nx * s + k;
#pragma unroll
    for (int i = 0; i < D; ++i) {
      const float a = vt[i * s];
      const float p = __fadd_rn(xs[i], __fmul_rn(xs[D + i], dt));
      const float vel = __fadd_rn(xs[D + i], __fmul_rn(a, dt));
      xs[i] = p;
      xs[D + i] = vel;
    }
#pragma unroll
    for (int i = 0; i < nx; ++i) xt[i * s] = xs[i];
  }
}

__global__ void unicycle_kernel(DeviceBatch b, const float* __restrict__ v, float* __restrict__ x) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float px = b.iter->x0[0], py = b.iter->x0[1], th = b.iter->x0[2];
  x[k] = px; x[s + k] = py; x[2 * s + k] = th;
  const float dt = b.dt;
  for (int t = 0; t < b.horizon; ++t) {
    const float vel = v[(static_cast<long long>(t) * 2) * s + k];
    const float w = v[(static_cast<long long>(t) * 2 + 1) * s + k];
    float sn, cs;
    philox::sincos_2pi(__fmul_rn(th, 0.159154943f), &sn, &cs);
    px = __fadd_rn(px, __fmul_rn(__fmul_rn(vel, cs), dt));
    py = __fadd_rn(py, __fmul_rn(__fmul_rn(vel, sn), dt));
    th = __fadd_rn(th, __fmul_rn(w, dt));
    float* xt = x + static_cast<long long>(t + 1) * 3 * s + k;
    xt[0] = px; xt[s] = py; xt[2 * s] = th;
  }
}

}  // namespace

class DoubleIntegratorCuda final : public DynamicsCuda {
 public:
  explicit DoubleIntegratorCuda(const DoubleIntegrator* d) : d_(d) {}
  void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) override {
    launch_box_clamp(b, box_of(*d_), v, stream);
  }
  void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) override {
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    auto st = static_cast<cudaStream_t>(stream);
    switch (d_->dims_) {
      case 1: double_integrator_kernel<1><<<blocks, threads, 0, st>>>(b, v, x); break;
      case 2: double_integrator_kernel<2><<<blocks, threads, 0, st>>>(b, v, x); break;
      default: double_integrator_kernel<3><<<blocks, threads, 0, st>>>(b, v, x); break;
    }
  }

 private:
  const DoubleIntegrator* d_;
};

class UnicycleCuda final : public DynamicsCuda {
 public:
  explicit UnicycleCuda(const Unicycle* d) : d_(d) {}
  void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) override {
    launch_box_clamp(b, box_of(*d_), v, stream);
  }
  void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) override {
    const int threads = 128, blocks = (b.rollouts + threads - 1) / threads;
    unicycle_kernel<<<blocks, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, v, x);
  }

 private:
  const Unicycle* d_;
};

DynamicsCuda* DoubleIntegrator::cuda() {
  if (!cuda_) cuda_ = std::make_unique<DoubleIntegratorCuda>(this);
  return cuda_.get();
}

DynamicsCuda* Unicycle::cuda() {
  if (!cuda_) cuda_ = std::make_unique<UnicycleCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
