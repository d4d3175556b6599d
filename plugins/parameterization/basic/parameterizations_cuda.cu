// GPU halves of the `direct`, `smooth` and `spline` parameterisations
// (mppi::ParameterizationCuda, mppi/parameterization.hpp): the same IEEE
// operations in the same order as the CPU code of parameterizations.cpp
// (explicitly rounded float and double operations, and --fmad=false for the
// rest), so the device's controls, control costs and shifts are the CPU's
// floats. Tables (the spline's knot weights) come from the bound CPU object.
#include <cuda_runtime.h>

#include <memory>
#include <string>
#include <vector>

#include "parameterizations.hpp"

namespace mppi::plugins {

namespace {

constexpr int kThreads = 128;

cudaStream_t st(CudaStream s) { return static_cast<cudaStream_t>(s); }

int lane_blocks(int lanes) { return (lanes + kThreads - 1) / kThreads; }

// ---- direct -----------------------------------------------------------------------------

__global__ void copy_kernel(int steps, int nu, int lanes, const float* __restrict__ theta, float* __restrict__ u) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= lanes || t >= steps) return;
  for (int j = 0; j < nu; ++j) {
    const long long i = (static_cast<long long>(t) * nu + j) * lanes + k;
    u[i] = theta[i];
  }
}

// One block: theta (T x nu) moved by one step, the last step from `tail`
// (or 0 where tail is null: `smooth` holds the last control).
__global__ void shift_kernel(int T, int nu, float* __restrict__ theta, const float* __restrict__ tail) {
  const int n = T * nu;
  for (int base = 0; base < n - nu; base += blockDim.x) {
    const int i = base + threadIdx.x;
    const float val = i < n - nu ? theta[i + nu] : 0.f;
    __syncthreads();
    if (i < n - nu) theta[i] = val;
    __syncthreads();
  }
  for (int j = threadIdx.x; j < nu; j += blockDim.x) theta[(T - 1) * nu + j] = tail ? tail[j] : 0.f;
}

// ---- smooth -----------------------------------------------------------------------------

// u_0 = a + dt theta_0, u_t = u_{t-1} + dt theta_t: one thread per (lane, channel).
__global__ void integrate_kernel(int T, int nu, int lanes, float dt, const float* __restrict__ theta,
                                 const float* __restrict__ anchor, float* __restrict__ u) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int j = blockIdx.y;
  if (k >= lanes || j >= nu) return;
  const long long step = static_cast<long long>(nu) * lanes;
  const long long i0 = static_cast<long long>(j) * lanes + k;
  float prev = __fadd_rn(anchor[j], __fmul_rn(dt, theta[i0]));
  u[i0] = prev;
  for (int t = 1; t < T; ++t) {
    const long long i = i0 + t * step;
    prev = __fadd_rn(prev, __fmul_rn(dt, theta[i]));
    u[i] = prev;
  }
}

struct SmoothWeights {
  double w[kMaxControlDim];
};

// step(t, k) += w_j (u_t,j - u_t-1,j)^2 (u_-1 = anchor), channels in order,
// channels with w_j = 0 skipped (as the CPU does). One thread per (lane, step).
__global__ void smoothness_kernel(int T, int nu, int lanes, SmoothWeights sw, const float* __restrict__ u,
                                  const float* __restrict__ anchor, double* __restrict__ step) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= lanes || t >= T) return;
  double* s = step + static_cast<long long>(t) * lanes + k;
  double acc = *s;
  for (int j = 0; j < nu; ++j) {
    const double w = sw.w[j];
    if (w == 0.0) continue;
    const float cur = u[(static_cast<long long>(t) * nu + j) * lanes + k];
    const float prev = t == 0 ? anchor[j] : u[(static_cast<long long>(t - 1) * nu + j) * lanes + k];
    const double d = __dsub_rn(static_cast<double>(cur), static_cast<double>(prev));
    acc = __dadd_rn(acc, __dmul_rn(__dmul_rn(w, d), d));
  }
  *s = acc;
}

// ---- spline -----------------------------------------------------------------------------

// u(t, j, k) = sum_m w[t][m] theta(idx[t][m], j, k), `terms` terms (2 linear, 4 cubic),
// the first a product, the others added in order. One thread per (lane, step).
__global__ void interpolate_kernel(int T, int nu, int lanes, int terms, const int* __restrict__ idx,
                                   const float* __restrict__ w, const float* __restrict__ theta,
                                   float* __restrict__ u) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= lanes || t >= T) return;
  const int* ix = idx + 4 * t;
  const float* wt = w + 4 * t;
  for (int j = 0; j < nu; ++j) {
    float acc = __fmul_rn(wt[0], theta[(static_cast<long long>(ix[0]) * nu + j) * lanes + k]);
    for (int m = 1; m < terms; ++m)
      acc = __fadd_rn(acc, __fmul_rn(wt[m], theta[(static_cast<long long>(ix[m]) * nu + j) * lanes + k]));
    u[(static_cast<long long>(t) * nu + j) * lanes + k] = acc;
  }
}

// One block: knot i takes the old curve at tau_i + 1 (the four-term sum from
// 0.f, as the CPU's shift), or `tail` past the end (tail_flag[i]).
__global__ void spline_shift_kernel(int P, int nu, const int* __restrict__ idx, const float* __restrict__ w,
                                    const int* __restrict__ tail_flag, float* __restrict__ theta,
                                    float* __restrict__ old, const float* __restrict__ tail) {
  const int n = P * nu;
  for (int i = threadIdx.x; i < n; i += blockDim.x) old[i] = theta[i];
  __syncthreads();
  for (int e = threadIdx.x; e < n; e += blockDim.x) {
    const int i = e / nu, j = e - i * nu;
    if (tail_flag[i]) {
      theta[e] = tail[j];
      continue;
    }
    float v = 0.f;
    for (int m = 0; m < 4; ++m) v = __fadd_rn(v, __fmul_rn(w[4 * i + m], old[idx[4 * i + m] * nu + j]));
    theta[e] = v;
  }
}

// cudaMalloc + upload of a host vector; false (and the CUDA error cleared) on failure.
template <class T>
bool upload(T** dst, const std::vector<T>& src) {
  if (*dst) cudaFree(*dst);
  *dst = nullptr;
  if (cudaMalloc(dst, sizeof(T) * (src.empty() ? 1 : src.size())) != cudaSuccess ||
      (!src.empty() && cudaMemcpy(*dst, src.data(), sizeof(T) * src.size(), cudaMemcpyHostToDevice) != cudaSuccess)) {
    cudaGetLastError();
    if (*dst) cudaFree(*dst);
    *dst = nullptr;
    return false;
  }
  return true;
}

}  // namespace

// ---- the device halves ------------------------------------------------------------------

class DirectParameterizationCuda final : public ParameterizationCuda {
 public:
  explicit DirectParameterizationCuda(const DirectParameterization* p) : p_(p) {}
  void enqueue_to_controls(const DeviceBatch& b, const float* theta, const float* anchor, float* u,
                           CudaStream stream) override {
    (void)anchor;
    copy_kernel<<<dim3(lane_blocks(b.stride), b.horizon), kThreads, 0, st(stream)>>>(b.horizon, p_->nu_, b.stride,
                                                                                       theta, u);
  }
  void enqueue_shift(float* theta, const float* tail, CudaStream stream) override {
    shift_kernel<<<1, kThreads, 0, st(stream)>>>(p_->T_, p_->nu_, theta, tail);
  }

 private:
  const DirectParameterization* p_;
};

class SmoothParameterizationCuda final : public ParameterizationCuda {
 public:
  explicit SmoothParameterizationCuda(const SmoothParameterization* p) : p_(p) {}
  void enqueue_to_controls(const DeviceBatch& b, const float* theta, const float* anchor, float* u,
                           CudaStream stream) override {
    integrate_kernel<<<dim3(lane_blocks(b.stride), p_->nu_), kThreads, 0, st(stream)>>>(b.horizon, p_->nu_, b.stride,
                                                                                          p_->dt_, theta, anchor, u);
  }
  void enqueue_control_cost(const DeviceBatch& b, const float* u, const float* anchor, double* step,
                            CudaStream stream) override {
    SmoothWeights sw{};
    bool any = false;
    for (int j = 0; j < p_->nu_; ++j) {
      sw.w[j] = p_->w_[j];
      any |= sw.w[j] != 0.0;
    }
    if (!any) return;  // the CPU adds nothing either
    smoothness_kernel<<<dim3(lane_blocks(b.stride), b.horizon), kThreads, 0, st(stream)>>>(b.horizon, p_->nu_,
                                                                                             b.stride, sw, u, anchor,
                                                                                             step);
  }
  void enqueue_shift(float* theta, const float* tail, CudaStream stream) override {
    (void)tail;  // the last rate is 0: the last control is held
    shift_kernel<<<1, kThreads, 0, st(stream)>>>(p_->T_, p_->nu_, theta, nullptr);
  }

 private:
  const SmoothParameterization* p_;
};

class SplineParameterizationCuda final : public ParameterizationCuda {
 public:
  explicit SplineParameterizationCuda(const SplineParameterization* p) : p_(p) {}
  ~SplineParameterizationCuda() override { release(); }

  // The bound CPU object's tables: per step the knot indices and weights of
  // to_controls(), per knot those of shift() (weights_at(tau_i + 1)) or the tail flag.
  bool prepare(const DeviceBatch& b, std::string* error) override {
    (void)b;
    const int P = p_->P_, T = p_->T_, nu = p_->nu_;
    std::vector<int> sidx(static_cast<std::size_t>(P) * 4, 0), flag(P, 0);
    std::vector<float> sw(static_cast<std::size_t>(P) * 4, 0.f);
    for (int i = 0; i < P; ++i) {
      const double s = T > 1 ? static_cast<double>(i) * (T - 1) / (P - 1) + 1.0 : 1.0;
      if (s > T - 1) {
        flag[i] = 1;
        continue;
      }
      p_->weights_at(s, &sidx[static_cast<std::size_t>(i) * 4], &sw[static_cast<std::size_t>(i) * 4]);
    }
    release();
    const std::vector<float> scratch(static_cast<std::size_t>(P) * nu, 0.f);
    if (!upload(&idx_, p_->idx_) || !upload(&w_, p_->w_) || !upload(&sidx_, sidx) || !upload(&sw_, sw) ||
        !upload(&flag_, flag) || !upload(&old_, scratch)) {
      release();
      if (error) *error = "spline: allocating or uploading the knot tables failed (out of device memory?)";
      return false;
    }
    return true;
  }
  void enqueue_to_controls(const DeviceBatch& b, const float* theta, const float* anchor, float* u,
                           CudaStream stream) override {
    (void)anchor;
    interpolate_kernel<<<dim3(lane_blocks(b.stride), b.horizon), kThreads, 0, st(stream)>>>(
        b.horizon, p_->nu_, b.stride, p_->cubic_ ? 4 : 2, idx_, w_, theta, u);
  }
  void enqueue_shift(float* theta, const float* tail, CudaStream stream) override {
    spline_shift_kernel<<<1, kThreads, 0, st(stream)>>>(p_->P_, p_->nu_, sidx_, sw_, flag_, theta, old_, tail);
  }

 private:
  void release() {
    for (void* q : {static_cast<void*>(idx_), static_cast<void*>(w_), static_cast<void*>(sidx_),
                    static_cast<void*>(sw_), static_cast<void*>(flag_), static_cast<void*>(old_)})
      if (q) cudaFree(q);
    idx_ = sidx_ = flag_ = nullptr;
    w_ = sw_ = old_ = nullptr;
  }
  const SplineParameterization* p_;
  int* idx_ = nullptr;    // T x 4, to_controls()
  float* w_ = nullptr;    // T x 4
  int* sidx_ = nullptr;   // P x 4, shift()
  float* sw_ = nullptr;   // P x 4
  int* flag_ = nullptr;   // P: 1 = the knot takes the tail
  float* old_ = nullptr;  // P x nu, shift()'s copy
};

ParameterizationCuda* DirectParameterization::cuda() {
  if (!cuda_) cuda_ = std::make_unique<DirectParameterizationCuda>(this);
  return cuda_.get();
}

ParameterizationCuda* SmoothParameterization::cuda() {
  if (!cuda_) cuda_ = std::make_unique<SmoothParameterizationCuda>(this);
  return cuda_.get();
}

ParameterizationCuda* SplineParameterization::cuda() {
  if (!cuda_) cuda_ = std::make_unique<SplineParameterizationCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
