// GPU half of the colored sampler: the white normals by one thread per
// (rollout, step) with the CPU path's Philox counters, then the power-law
// filter by one thread per (rollout, colored control), in place from the last
// step back, summing in the CPU path's order (bit-identical with --fmad=false).
#include <cuda_runtime.h>

#include <memory>
#include <string>

#include "colored_sampler.hpp"
#include "mppi/philox.hpp"

namespace mppi::plugins {

namespace {

struct WhiteParams {
  float sd[kMaxControlDim];
  int colored[kMaxControlDim];
  int nu;
};

__global__ void white_kernel(DeviceBatch b, WhiteParams p, float* __restrict__ eps) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;
  if (k >= b.rollouts) return;
  const std::uint64_t seed = b.iter->seed, iteration = b.iter->iteration;
  const int nu = p.nu;
  const long long s = b.stride;
  float z[kMaxControlDim + 4];
  const int chunks = (nu + 3) / 4;
  for (int c = 0; c < chunks; ++c)
    philox::normals4(seed, iteration, static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(t),
                     static_cast<std::uint32_t>(c), &z[4 * c]);
  float* out = eps + static_cast<long long>(t) * nu * s + k;
  for (int j = 0; j < nu; ++j) out[j * s] = p.colored[j] ? z[j] : __fadd_rn(0.f, __fmul_rn(p.sd[j], z[j]));
}

// tables: per colored channel ci (in order of j), h then c, T floats each.
__global__ void filter_kernel(DeviceBatch b, int nu, int channel, const float* __restrict__ h,
                              const float* __restrict__ c, float* __restrict__ eps) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  float* col = eps + static_cast<long long>(channel) * s + k;  // element (t, channel, k) at col[t * nu * s]
  const long long step = static_cast<long long>(nu) * s;
  for (int t = b.horizon - 1; t >= 0; --t) {
    float acc = 0.f;
    for (int q = 0; q <= t; ++q) acc = __fadd_rn(acc, __fmul_rn(h[q], col[(t - q) * step]));
    col[t * step] = __fmul_rn(c[t], acc);
  }
}

}  // namespace

class ColoredSamplerCuda final : public SamplerCuda {
 public:
  explicit ColoredSamplerCuda(const ColoredSampler* s) : s_(s) {}
  ~ColoredSamplerCuda() override {
    if (tables_) cudaFree(tables_);
  }

  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (tables_) {
      cudaFree(tables_);
      tables_ = nullptr;
    }
    T_ = b.horizon;
    channels_.clear();
    std::vector<float> host;
    for (int j = 0; j < s_->n_; ++j) {
      if (!s_->colored_[j]) continue;
      const ColoredTables tb = colored_tables(s_->beta_[j], s_->sigma_[j] * std::sqrt(s_->scale_), T_);
      host.insert(host.end(), tb.h.begin(), tb.h.end());
      host.insert(host.end(), tb.c.begin(), tb.c.end());
      channels_.push_back(j);
    }
    if (host.empty()) return true;
    if (cudaMalloc(&tables_, sizeof(float) * host.size()) != cudaSuccess ||
        cudaMemcpy(tables_, host.data(), sizeof(float) * host.size(), cudaMemcpyHostToDevice) != cudaSuccess) {
      cudaGetLastError();
      *error = "colored sampler: allocating or uploading the filter tables failed";
      return false;
    }
    return true;
  }

  void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) override {
    const int threads = 128;
    const cudaStream_t st = static_cast<cudaStream_t>(stream);
    WhiteParams p{};
    p.nu = s_->n_;
    for (int j = 0; j < p.nu; ++j) {
      p.sd[j] = s_->sd_[j];
      p.colored[j] = s_->colored_[j];
    }
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon);
    white_kernel<<<grid, threads, 0, st>>>(b, p, eps);
    for (std::size_t ci = 0; ci < channels_.size(); ++ci) {
      const float* h = tables_ + 2 * ci * static_cast<std::size_t>(T_);
      filter_kernel<<<(b.rollouts + threads - 1) / threads, threads, 0, st>>>(b, p.nu, channels_[ci], h, h + T_,
                                                                               eps);
    }
  }
  // Philox counters of (seed, iteration, rollout, step), constant tables, no state between replays.
  bool counter_based() const override { return true; }

 private:
  const ColoredSampler* s_;
  float* tables_ = nullptr;
  int T_ = 0;
  std::vector<int> channels_;
};

SamplerCuda* ColoredSampler::cuda() {
  if (!cuda_) cuda_ = std::make_unique<ColoredSamplerCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
