// GPU halves of the smoothers. Savitzky-Golay: one block, the sequence staged
// in shared memory, one thread per (t, j) output (up to 1024); the same edge rules
// (mirror, or the executed history on the left) and the same double
// accumulation order as the CPU path, without FMA contraction, so both
// backends give the same floats.
#include <cuda_runtime.h>

#include <algorithm>
#include <memory>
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

__global__ void savgol_kernel(const float* __restrict__ u, float* __restrict__ out, int T, int nu, const double* __restrict__ c, int window,
                              bool use_history, const float* __restrict__ history,
                              const int* __restrict__ history_len) {
  extern __shared__ float su[];  // T * nu
  const int n = T * nu;
  for (int i = threadIdx.x; i < n; i += blockDim.x) su[i] = u[i];
  __syncthreads();
  const int half = window / 2;
  const int hl = use_history ? *history_len : 0;
  for (int o = blockIdx.x * blockDim.x + threadIdx.x; o < n; o += gridDim.x * blockDim.x) {
    const int t = o / nu, j = o % nu;
    double s = 0.0;
    for (int i = 0; i < window; ++i) {
      const int p = t - half + i;  // index into the padded sequence, relative to u_0
      double x;
      if (p < 0) {
        const int m = -p;
        x = (use_history && m <= hl) ? static_cast<double>(history[(hl - m) * nu + j])
                                     : static_cast<double>(su[mirror_index_d(p, T) * nu + j]);
      } else if (p >= T) {
        x = static_cast<double>(su[mirror_index_d(p, T) * nu + j]);
      } else {
        x = static_cast<double>(su[p * nu + j]);
      }
      s = __dadd_rn(s, __dmul_rn(c[i], x));
    }
    out[o] = static_cast<float>(s);
  }
}

}  // namespace

class SavgolCuda final : public SmootherCuda {
 public:
  explicit SavgolCuda(const SavitzkyGolaySmoother* s) : s_(s) {}
  ~SavgolCuda() override {
    if (d_c_) cudaFree(d_c_);
    if (d_tmp_) cudaFree(d_tmp_);
    for (float* p : retired_) cudaFree(p);
  }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    const auto& c = s_->coeffs_;
    if (c.empty()) {
      *error = "Savitzky-Golay coefficients are not prepared (init() not run)";
      return false;
    }
    const std::size_t n = static_cast<std::size_t>(std::max(b.horizon, s_->max_horizon_)) * b.nu;
    if (n > tmp_n_) {
      if (d_tmp_) retired_.push_back(d_tmp_);  // a graph captured earlier may still use it
      d_tmp_ = nullptr;
      tmp_n_ = 0;
      if (cudaMalloc(&d_tmp_, sizeof(float) * n) != cudaSuccess) {
        cudaGetLastError();
        *error = "Savitzky-Golay: cannot allocate the smoothing scratch buffer";
        return false;
      }
      tmp_n_ = n;
    }
    if (!d_c_) {
      cudaError_t e = cudaMalloc(&d_c_, sizeof(double) * c.size());
      if (e == cudaSuccess) e = cudaMemcpy(d_c_, c.data(), sizeof(double) * c.size(), cudaMemcpyHostToDevice);
      if (e != cudaSuccess) {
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
    const std::size_t shmem = sizeof(float) * static_cast<std::size_t>(horizon) * nu;
    // One thread per output (each is a chain of `window` dependent adds), 64
    // per block: every block stages the whole (short) sequence in shared
    // memory and computes its outputs, so the chains run on many
    // multiprocessors at once. The outputs go to a scratch copy (a block must
    // not overwrite what another has yet to stage) and are copied back.
    const int n = horizon * nu;
    if (static_cast<std::size_t>(n) > tmp_n_) return;  // not prepared for this size (prepare() checks)
    const int threads = 64;
    const int blocks = std::max(1, (n + threads - 1) / threads);
    auto* cs = static_cast<cudaStream_t>(stream);
    savgol_kernel<<<blocks, threads, shmem, cs>>>(u, d_tmp_, horizon, nu, d_c_, s_->window_,
                                                  s_->mode_ == "history", history, history_len);
    cudaMemcpyAsync(u, d_tmp_, sizeof(float) * n, cudaMemcpyDeviceToDevice, cs);
  }

 private:
  const SavitzkyGolaySmoother* s_;
  double* d_c_ = nullptr;
  float* d_tmp_ = nullptr;  // smoothed sequence before the copy back
  std::size_t tmp_n_ = 0;
  std::vector<float*> retired_;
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
