// GPU halves of the smoothers. Savitzky-Golay: one block, the sequence staged
// in shared memory, one thread per (t, j) output (up to 1024); the same edge rules
// (mirror, or the executed history on the left) and the same double
// accumulation order as the CPU path, without FMA contraction, so both
// backends give the same floats.
#include <cuda_runtime.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "savitzky_golay.hpp"

namespace mppi::plugins {

namespace {

__device__ __forceinline__ int mirror_index_d(int i, int n) {
  if (n == 1) return 0;
  const int period = 2 * (n - 1);
  i %= period;
  if (i < 0) i += period;
  return i < n ? i : period - i;
}

// One block. The padded sequence (the CPU's: mirror, or the executed history
// on the left) is built once in shared memory, in double, then every output
// (t, j) is the window's dot product over it and is written back to u in
// place (one block, so no output can overwrite what another block has yet to
// read). Same double operations in the same order as the CPU path.
__global__ void savgol_kernel(float* __restrict__ u, int T, int nu, const double* __restrict__ c, int window,
                              bool use_history, const float* __restrict__ history,
                              const int* __restrict__ history_len) {
  extern __shared__ double sc[];  // window coefficients, then (T + 2 half) x nu padded values
  const int half = window / 2;
  const int P = T + 2 * half;
  double* pad = sc + window;
  const int hl = use_history ? *history_len : 0;
  for (int i = threadIdx.x; i < window; i += blockDim.x) sc[i] = c[i];
  for (int e = threadIdx.x; e < P * nu; e += blockDim.x) {
    const int q = e / nu, j = e - q * nu;
    const int p = q - half;  // position relative to u_0
    float x;
    if (p < 0 && use_history && -p <= hl) x = history[(hl + p) * nu + j];
    else if (p < 0 || p >= T) x = u[mirror_index_d(p, T) * nu + j];
    else x = u[p * nu + j];
    pad[e] = static_cast<double>(x);
  }
  __syncthreads();
  const int n = T * nu;
  for (int o = threadIdx.x; o < n; o += blockDim.x) {
    const double* x = pad + o;  // (t, j): padded entries (t + i, j), i = 0 .. window-1
    double s = 0.0;
#pragma unroll 8
    for (int i = 0; i < window; ++i) s = __dadd_rn(s, __dmul_rn(sc[i], x[i * nu]));
    u[o] = static_cast<float>(s);
  }
}

}  // namespace

class SavgolCuda final : public SmootherCuda {
 public:
  explicit SavgolCuda(const SavitzkyGolaySmoother* s) : s_(s) {}
  ~SavgolCuda() override {
    if (d_c_) cudaFree(d_c_);
  }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    const auto& c = s_->coeffs_;
    if (c.empty()) {
      *error = "Savitzky-Golay coefficients are not prepared (init() not run)";
      return false;
    }
    const std::size_t n = static_cast<std::size_t>(std::max(b.horizon, s_->max_horizon_)) * b.nu;
    const std::size_t shmem = shared_bytes(std::max(b.horizon, s_->max_horizon_), b.nu);
    if (shmem > kMaxShared) {
      *error = "Savitzky-Golay: horizon x nu = " + std::to_string(n) + " does not fit the kernel's " +
               std::to_string(kMaxShared / 1024) + " KB of shared memory; shorten controller.horizon";
      return false;
    }
    if (!d_c_) {
      cudaError_t e = cudaMalloc(&d_c_, sizeof(double) * c.size());
      if (e == cudaSuccess) e = cudaMemcpy(d_c_, c.data(), sizeof(double) * c.size(), cudaMemcpyHostToDevice);
      if (e != cudaSuccess) {
        cudaGetLastError();
        *error = std::string("uploading the coefficients: ") + cudaGetErrorString(e);
        return false;
      }
    }
    return true;
  }
  void enqueue_smooth(float* u, int horizon, int nu, const float* history, const int* history_len,
                      int history_capacity, CudaStream stream) override {
    (void)history_capacity;
    if (horizon < 1 || horizon > s_->max_horizon_) return;  // as the CPU path: not prepared for this size
    // One thread per output, up to 1024 (each output is a chain of `window`
    // dependent adds, ~0.5 us; one block avoids a scratch copy and a second node).
    const int n = horizon * nu;
    const int threads = std::min(1024, (n + 31) / 32 * 32);
    const std::size_t shmem = shared_bytes(horizon, nu);
    savgol_kernel<<<1, threads, shmem, static_cast<cudaStream_t>(stream)>>>(u, horizon, nu, d_c_, s_->window_,
                                                                             s_->mode_ == "history", history,
                                                                             history_len);
  }


 private:
  const SavitzkyGolaySmoother* s_;
  double* d_c_ = nullptr;
  static constexpr std::size_t kMaxShared = 48 * 1024;  // without an opt-in attribute
  std::size_t shared_bytes(int horizon, int nu) const {
    const std::size_t w = static_cast<std::size_t>(s_->window_);
    return sizeof(double) * (w + (static_cast<std::size_t>(horizon) + 2 * (w / 2)) * nu);
  }
};

class NoSmootherCuda final : public SmootherCuda {
 public:
  void enqueue_smooth(float*, int, int, const float*, const int*, int, CudaStream) override {}
};

SmootherCuda* SavitzkyGolaySmoother::cuda() {
  if (!cuda_) cuda_ = std::make_unique<SavgolCuda>(this);
  return cuda_.get();
}

SmootherCuda* NoSmoother::cuda() {
  if (!cuda_) cuda_ = std::make_unique<NoSmootherCuda>();
  return cuda_.get();
}

}  // namespace mppi::plugins
