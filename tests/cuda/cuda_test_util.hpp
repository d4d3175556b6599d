// cuda_test_util.hpp - pipeline setup shared by the CUDA backend tests
// (test_cuda_backend.cpp) and the GPU timing sweep (cuda_bench.cpp): real
// plugins from the build tree, created with parameters through the registry,
// and the paper's quadrotor problem pieces; a refresh block for device halves
// driven without the optimizer. Host code only (g++ or nvcc).
#pragma once

#include <cuda_runtime.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/cuda_refresh.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/registry.hpp"
#include "mppi/sampler.hpp"
#include "mppi/smoother.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi_cuda_test {

using Params = std::map<std::string, mppi::ParamValue>;

/// The folder of the running executable ("." if unknown).
inline std::string exe_dir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  return std::filesystem::path(buf).parent_path().string();
}

/// Creates plugin `name` of `kind` from `registry`, assigns every optional
/// parameter its default, then `params`, and initialises it as `instance`.
/// Null with a one-line reason in *error on failure (unknown plugin or
/// parameter, invalid value, init error).
template <class T>
std::shared_ptr<T> make_plugin(mppi::Registry& registry, const std::string& name, mppi::PluginKind kind,
                               const Params& params, mppi::InitContext ctx, const std::string& instance,
                               std::string* error) {
  auto p = registry.create_as<T>(name, kind, error);
  if (!p) return nullptr;
  mppi::ParameterDeclarer d;
  p->declare_parameters(d);
  for (const auto& s : d.specs())
    if (!s->required) s->assign(s->default_value);
  for (const auto& [k, v] : params) {
    const mppi::ParamSpec* s = d.find(k);
    if (!s) {
      *error = instance + " (" + name + "): no parameter '" + k + "'";
      return nullptr;
    }
    std::string why;
    if (!s->IsValid(v, &why)) {
      *error = instance + "." + k + ": " + why;
      return nullptr;
    }
    s->assign(v);
  }
  ctx.instance = instance;
  if (!p->init(ctx, error)) return nullptr;
  return p;
}

/// The refresh block of device halves driven without the optimizer (the
/// refresh contract of mppi/cuda.hpp): laid out by mppi::CudaRefreshLayout
/// (no head), in pinned host and device memory, bound to the parts on
/// construction (so before their prepare()).
class RefreshDriver {
 public:
  explicit RefreshDriver(std::vector<mppi::CudaPart*> parts) : layout_(0, std::move(parts)) {
    if (layout_.bytes() > 0 &&
        (cudaMalloc(&device_, layout_.bytes()) != cudaSuccess ||
         cudaMallocHost(&host_, layout_.bytes()) != cudaSuccess)) {
      cudaGetLastError();
      return;
    }
    ok_ = true;
    layout_.bind(host_, device_);
  }
  ~RefreshDriver() {
    if (device_) cudaFree(device_);
    if (host_) cudaFreeHost(host_);
  }
  RefreshDriver(const RefreshDriver&) = delete;
  RefreshDriver& operator=(const RefreshDriver&) = delete;
  bool ok() const { return ok_; }
  /// What a replay starts with: bind, every part's before_replay(), the
  /// block copied host to device (waited for).
  void refresh(cudaStream_t stream = nullptr) {
    layout_.bind(host_, device_);
    for (std::size_t i = 0; i < layout_.parts(); ++i)
      if (layout_.part(i)) layout_.part(i)->before_replay(stream);
    if (layout_.bytes() > 0) cudaMemcpyAsync(device_, host_, layout_.bytes(), cudaMemcpyHostToDevice, stream);
    cudaStreamSynchronize(stream);
  }

 private:
  mppi::CudaRefreshLayout layout_;
  void* device_ = nullptr;
  void* host_ = nullptr;
  bool ok_ = false;
};

/// Plugin instances of one optimizer (one set per backend, so that a CPU and
/// a GPU optimizer start from the same state).
struct Pipeline {
  std::shared_ptr<mppi::Dynamics> dyn;
  std::shared_ptr<mppi::Sampler> sampler;
  std::shared_ptr<mppi::Smoother> smoother;
  std::vector<mppi::WeightedCost> costs;
  std::unique_ptr<mppi::VoxelGrid> map;
  mppi::PipelinePlugins plugins() const {
    mppi::PipelinePlugins p;
    p.dynamics = dyn;
    p.sampler = sampler;
    p.smoother = smoother;
    p.costs = costs;
    p.map = map.get();
    return p;
  }
};

/// The paper's Sigma_u = diag(2.5, 5e-3, 5e-3, 5e-3) as standard deviations [N, N m, N m, N m].
inline std::vector<double> paper_sigma() {
  return {std::sqrt(2.5), std::sqrt(5e-3), std::sqrt(5e-3), std::sqrt(5e-3)};
}

/// The Savitzky-Golay window for horizon T: the paper's 51, or the largest odd window that fits.
inline int sg_window(int T) { return T >= 51 ? 51 : (T % 2 ? T : T - 1); }

/// The paper's quadrotor problem on `map`: quadrotor dynamics, Gaussian noise
/// with the paper's Sigma_u, Savitzky-Golay (window sg_window(T), order 3 or
/// less, `sg_mode`) and the quadrotor_navigation cost, K rollouts of T steps of
/// 0.02 s (cost_params: the cost's parameters other than its defaults). On
/// failure the pipeline has no dynamics and *error says why.
inline Pipeline quadrotor_pipeline(mppi::Registry& registry, int K, int T, std::unique_ptr<mppi::VoxelGrid> map,
                                   const std::string& sg_mode, std::string* error, const Params& cost_params = {}) {
  using mppi::PluginKind;
  Pipeline p;
  p.map = std::move(map);
  // Something failed: no half-made pipeline (the others were made against its dynamics).
  auto failed = [&p] {
    p.costs.clear();
    p.smoother.reset();
    p.sampler.reset();
    p.dyn.reset();
    return std::move(p);
  };
  mppi::InitContext ctx;
  ctx.rollouts = K;
  ctx.horizon = T;
  ctx.dt = 0.02;
  ctx.map = p.map.get();
  p.dyn = make_plugin<mppi::Dynamics>(registry, "quadrotor", PluginKind::kDynamics, {}, ctx, "dynamics", error);
  if (!p.dyn) return failed();
  ctx.dynamics = p.dyn.get();
  p.sampler = make_plugin<mppi::Sampler>(registry, "gaussian", PluginKind::kSampler, {{"sigma", paper_sigma()}}, ctx,
                                         "sampler", error);
  if (!p.sampler) return failed();
  const int w = sg_window(T);
  p.smoother = make_plugin<mppi::Smoother>(
      registry, "savitzky_golay", PluginKind::kSmoother,
      {{"window", std::int64_t(w)}, {"order", std::int64_t(w > 3 ? 3 : w - 1)}, {"mode", sg_mode}}, ctx, "smoother",
      error);
  if (!p.smoother) return failed();
  auto cost =
      make_plugin<mppi::Cost>(registry, "quadrotor_navigation", PluginKind::kCost, cost_params, ctx, "costs.navigation",
                              error);
  if (!cost) return failed();
  p.costs.push_back({cost, 1.0});
  return p;
}

}  // namespace mppi_cuda_test
