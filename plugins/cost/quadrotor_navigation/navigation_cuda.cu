// GPU half of quadrotor_navigation: one thread per (step, rollout), the voxel
// map read from the core's device copy (DeviceBatch::map, uploaded where it
// changed), the reference-dependent tables (NavCostParams) in the part's
// refresh slice (written in before_replay(), copied with the whole refresh
// block every replay). Same formula and order of operations as the CPU path.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>
#include <string>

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
  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (b.nx != quad::kStateDim) {
      *error = "quadrotor_navigation needs the 12-element quadrotor state";
      return false;
    }
    if (c_->map_ && !b.map.cells) {
      *error = "the cost reads a map but the optimizer has no device copy of it (PipelinePlugins::map is null)";
      return false;
    }
    if (!params_h_ || !params_d_) {
      *error = "quadrotor_navigation: no refresh slice bound for the cost tables (refresh_bytes() = " +
               std::to_string(sizeof(quad::NavCostParams)) + "; the driver must bind_refresh() before prepare())";
      return false;
    }
    st_ = statics();
    before_replay(nullptr);
    return true;
  }
  std::size_t refresh_bytes() const override { return sizeof(quad::NavCostParams); }
  // A dynamics that compiled navigation_device.cuh in evaluates this cost in
  // its rollout (the quadrotor's fused kernel).
  FusedCost fused() const override {
    FusedCost f;
    f.key = kNavFusedKey;
    f.params = params_d_;
    f.statics = &st_;
    f.statics_bytes = sizeof(NavStatic);
    return f;
  }
  void bind_refresh(void* host, const void* device) override {
    params_h_ = static_cast<quad::NavCostParams*>(host);
    params_d_ = static_cast<const quad::NavCostParams*>(device);
  }
  void before_replay(CudaStream) override { std::memcpy(params_h_, &c_->nav_, sizeof(quad::NavCostParams)); }
  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out,
                    double* terminal, CudaStream stream) override {
    (void)v;
    const int threads = 128;
    const dim3 grid((b.rollouts + threads - 1) / threads, b.horizon + 1);
    navigation_kernel<<<grid, threads, 0, static_cast<cudaStream_t>(stream)>>>(b, st_, params_d_, x, weight, out,
                                                                               terminal);
  }

 private:
  NavStatic statics() const {
    NavStatic st{};
    st.use_map = c_->map_ ? 1 : 0;
    st.collision_radius = static_cast<float>(c_->collision_radius_);
    st.terminal_weight = static_cast<float>(c_->terminal_weight_);
    st.clearance_radius = static_cast<float>(c_->clearance_radius_);
    return st;
  }
  const QuadrotorNavigationCost* c_;
  NavStatic st_{};  // statics(), set in prepare() (constant over a run)
  // The reference-dependent tables: this part's refresh slice (host, device).
  quad::NavCostParams* params_h_ = nullptr;
  const quad::NavCostParams* params_d_ = nullptr;
};

CostCuda* QuadrotorNavigationCost::cuda() {
  if (!cuda_) cuda_ = std::make_unique<NavigationCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
