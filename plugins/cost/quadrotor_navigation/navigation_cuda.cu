// GPU half of quadrotor_navigation: one thread per (step, rollout), the voxel
// map read from the core's device copy (DeviceBatch::map, uploaded where it
// changed), the reference-dependent tables (NavCostParams) in the part's slice
// of the core's refresh block (copied every replay with the iteration blocks;
// written in before_replay()). Same formula and order of operations as the CPU path.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>

#include "navigation_device.cuh"
#include "quadrotor_navigation.hpp"

namespace mppi::plugins {

namespace {

using namespace nav_device;

__global__ void navigation_kernel(DeviceBatch b, NavStatic st, const quad::NavCostParams* __restrict__ Pd,
                                  const float* __restrict__ x, double weight, double* __restrict__ out,
                                  double* __restrict__ term) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  const int t = blockIdx.y;  // 0..T-1 running cost of x[t+1]; T terminal cost of x[T]
  if (k >= b.rollouts) return;
  const long long s = b.stride;
  const quad::NavCostParams& P = *Pd;
  const bool terminal = t == b.horizon;
  const float* xt = x + static_cast<long long>(terminal ? b.horizon : t + 1) * quad::kStateDim * s + k;
  auto xs = [&](int i) { return xt[i * s]; };
  if (terminal) {
    if (st.terminal_weight == 0.f) return;
    term[k] += weight * static_cast<double>(terminal_cost(P, st, xs));
    return;
  }
  out[static_cast<long long>(t) * s + k] += weight * static_cast<double>(running_cost(b.map, P, st, xs));
}

}  // namespace

class NavigationCuda final : public CostCuda {
 public:
  explicit NavigationCuda(const QuadrotorNavigationCost* c) : c_(c) {}
  ~NavigationCuda() override {
    if (d_params_) cudaFree(d_params_);
    if (h_params_) cudaFreeHost(h_params_);
  }
  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (b.nx != quad::kStateDim) {
      *error = "quadrotor_navigation needs the 12-element quadrotor state";
      return false;
    }
    if (c_->map_ && !b.map.cells) {
      *error = "the cost reads a map but the optimizer has no device copy of it (PipelinePlugins::map is null)";
      return false;
    }
    st_ = statics();
    if (bound_h_) {  // the core's refresh block
      before_replay(nullptr);
      return true;
    }
    if (!d_params_) {
      cudaError_t e = cudaMalloc(&d_params_, sizeof(quad::NavCostParams));
      if (e == cudaSuccess) e = cudaMallocHost(&h_params_, sizeof(quad::NavCostParams));
      if (e != cudaSuccess) {
        *error = std::string("allocating the cost tables: ") + cudaGetErrorString(e);
        return false;
      }
    }
    before_replay(nullptr);
    return true;
  }
  std::size_t refresh_bytes() const override { return sizeof(quad::NavCostParams); }
  // A dynamics that compiled navigation_device.cuh in evaluates this cost in
  // its rollout (the quadrotor's fused kernel).
  FusedCost fused() const override {
    FusedCost f;
    f.key = kNavFusedKey;
    f.params = device_params();
    f.statics = &st_;
    f.statics_bytes = sizeof(NavStatic);
    return f;
  }
  void bind_refresh(void* host, const void* device) override {
    bound_h_ = static_cast<quad::NavCostParams*>(host);
    bound_d_ = static_cast<const quad::NavCostParams*>(device);
  }
  void before_replay(CudaStream) override {
    std::memcpy(bound_h_ ? bound_h_ : h_params_, &c_->nav_, sizeof(quad::NavCostParams));
  }
  void enqueue_refresh(CudaStream stream) override {
    if (bound_d_) return;
    cudaMemcpyAsync(d_params_, h_params_, sizeof(quad::NavCostParams), cudaMemcpyHostToDevice,
                    static_cast<cudaStream_t>(stream));
  }
  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out,
                    double* terminal, CudaStream stream) override {
    (void)v;
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    navigation_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, st_, device_params(), x, weight,
                                                                               out, terminal);
  }

 private:
  // The tables the kernels read: the core's refresh slice, or this part's own buffer.
  const quad::NavCostParams* device_params() const { return bound_d_ ? bound_d_ : d_params_; }
  NavStatic statics() const {
    NavStatic st{};
    st.use_map = c_->map_ ? 1 : 0;
    st.collision_radius = static_cast<float>(c_->collision_radius_);
    st.terminal_weight = static_cast<float>(c_->terminal_weight_);
    return st;
  }
  const QuadrotorNavigationCost* c_;
  NavStatic st_{};  // statics(), set in prepare() (constant over a run)
  quad::NavCostParams* d_params_ = nullptr;
  quad::NavCostParams* h_params_ = nullptr;
  quad::NavCostParams* bound_h_ = nullptr;        // slice of the core's refresh block
  const quad::NavCostParams* bound_d_ = nullptr;  // and its device copy
};

CostCuda* QuadrotorNavigationCost::cuda() {
  if (!cuda_) cuda_ = std::make_unique<NavigationCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
