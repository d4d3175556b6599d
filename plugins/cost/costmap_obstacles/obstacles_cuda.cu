// GPU half of the `obstacles` cost (obstacles.hpp says how the costmap reaches
// the device): each rollout's T steps are scored by kSlots threads
// (obstacles_block(), obstacles_device.cuh, which a fused rollout evaluates
// inline: fused()), twice:
// first for the total A and the colliding step, then writing the per-step costs, with the
// arithmetic of obstacles_math.hpp and the tables of the cycle from this part's
// refresh slice (staged in shared memory per block). --fmad=false: the CPU
// path's float operations.
#include <cuda_runtime.h>

#include <cstring>
#include <memory>
#include <string>

#include "mppi/ground/models.hpp"
#include "obstacles.hpp"
#include "obstacles_device.cuh"

namespace mppi::plugins {

namespace {

using obstacles::ObstacleParams;

// Block: kLanes rollouts (threadIdx.x) x kSlots time slots (threadIdx.y);
// the body is obstacles_block() (obstacles_device.cuh), which fused kernels
// call too.
constexpr int kLanes = 16, kSlots = 16;

__global__ void __launch_bounds__(kLanes* kSlots)
    obstacles_kernel(DeviceBatch b, costmap2d::DeviceCostmapView m, const ObstacleParams* __restrict__ Pd,
                     const float* __restrict__ x, double weight, double* __restrict__ out) {
  __shared__ float term[2 * 2 * 256];
  __shared__ float part[kSlots * kLanes];
  __shared__ int first_hit[kLanes];
  obstacles::obstacles_block(b, m, Pd, x, weight, out, obstacles::ObstaclesShared{term, part, first_hit});
}

bool cuda_ok(cudaError_t e, const char* what, std::string* error) {
  if (e == cudaSuccess) return true;
  *error = std::string("obstacles: ") + what + ": " + cudaGetErrorString(e);
  return false;
}

}  // namespace

class ObstaclesCostCuda final : public CostCuda {
 public:
  explicit ObstaclesCostCuda(ObstaclesCost* c) : c_(c) {}
  ~ObstaclesCostCuda() override {
    if (cells_d_) cudaFree(cells_d_);
    if (staging_) cudaFreeHost(staging_);
  }

  bool prepare(const DeviceBatch& b, std::string* error) override {
    if (!params_h_ || !params_d_) {
      *error = std::string(c_->name()) + ": no refresh slice bound for the cost's values (refresh_bytes() = " +
               std::to_string(sizeof(ObstacleParams)) + "; the driver must bind_refresh() before prepare())";
      return false;
    }
    const ObstacleParams& P = c_->P_;
    const int need = (P.ix > P.iy ? P.ix : P.iy) + 1;
    if (b.nx < need || (P.consider_footprint && b.nx <= P.iyaw)) {
      *error = std::string(c_->name()) + ": the device batch has " + std::to_string(b.nx) +
               " states, fewer than the pose layout reads";
      return false;
    }
    costmap2d::Costmap2D& map = c_->mutable_costmap();
    const std::size_t n = map.cell_count();
    if (!cells_d_ || n != cells_n_) {
      if (cells_d_) cudaFree(cells_d_);
      if (staging_) cudaFreeHost(staging_);
      cells_d_ = nullptr;
      staging_ = nullptr;
      if (!cuda_ok(cudaMalloc(reinterpret_cast<void**>(&cells_d_), n), "allocating the device costmap", error))
        return false;
      if (!cuda_ok(cudaMallocHost(reinterpret_cast<void**>(&staging_), n), "allocating the pinned staging costmap",
                   error))
        return false;
      cells_n_ = n;
    }
    std::memcpy(staging_, map.data(), n);
    if (!cuda_ok(cudaMemcpy(cells_d_, staging_, n, cudaMemcpyHostToDevice), "uploading the costmap", error))
      return false;
    map.clear_changes();
    std::memcpy(params_h_, &c_->P_, sizeof(ObstacleParams));
    return true;
  }

  std::size_t refresh_bytes() const override { return sizeof(ObstacleParams); }
  void bind_refresh(void* host, const void* device) override {
    params_h_ = static_cast<ObstacleParams*>(host);
    params_d_ = static_cast<const ObstacleParams*>(device);
  }

  // The per-cycle values into the refresh slice; the rows of the costmap
  // windows changed since the last replay up, on `stream` (ahead of the
  // graph launch on the same stream).
  void before_replay(CudaStream stream) override {
    std::memcpy(params_h_, &c_->P_, sizeof(ObstacleParams));
    costmap2d::Costmap2D& map = c_->mutable_costmap();
    if (!cells_d_ || map.cell_count() != cells_n_) return;
    if (!map.all_dirty() && map.dirty_windows().empty()) return;
    const auto st = static_cast<cudaStream_t>(stream);
    const std::size_t nx = static_cast<std::size_t>(map.nx());
    const auto rows = [&](int y0, int y1) {
      if (y1 <= y0) return;
      const std::size_t off = static_cast<std::size_t>(y0) * nx, len = static_cast<std::size_t>(y1 - y0) * nx;
      std::memcpy(staging_ + off, map.data() + off, len);
      cudaMemcpyAsync(cells_d_ + off, staging_ + off, len, cudaMemcpyHostToDevice, st);
    };
    if (map.all_dirty()) {
      rows(0, map.ny());
    } else {
      // Row spans of the windows, overlapping spans merged (each row copied once).
      int lo = 0, hi = 0;
      bool open = false;
      for (int y = 0; y < map.ny(); ++y) {
        bool in = false;
        for (const auto& w : map.dirty_windows())
          if (!w.empty() && y >= w.y0 && y < w.y1) {
            in = true;
            break;
          }
        if (in) {
          if (!open) lo = y;
          open = true;
          hi = y + 1;
        } else if (open) {
          rows(lo, hi);
          open = false;
        }
      }
      if (open) rows(lo, hi);
    }
    map.clear_changes();
  }

  void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight, double* out, double* terminal,
                    CudaStream stream) override {
    (void)v;
    (void)terminal;  // no terminal cost
    costmap2d::DeviceCostmapView m = c_->costmap().view();
    m.cells = cells_d_;
    const int blocks = (b.rollouts + kLanes - 1) / kLanes;
    obstacles_kernel<<<blocks, dim3(kLanes, kSlots), 0, static_cast<cudaStream_t>(stream)>>>(b, m, params_d_, x,
                                                                                           weight, out);
  }
  // Fusable: a dynamics that compiled obstacles_device.cuh in evaluates
  // obstacles_block() in its rollout kernel with these parameters and this
  // view of the device costmap (frozen at capture, as enqueue_cost()'s).
  FusedCost fused() const override {
    view_ = c_->costmap().view();
    view_.cells = cells_d_;
    FusedCost f;
    f.key = obstacles::kObstaclesFusedKey;
    f.params = params_d_;
    f.statics = &view_;
    f.statics_bytes = sizeof(view_);
    return f;
  }

 private:
  ObstaclesCost* c_;
  ObstacleParams* params_h_ = nullptr;
  const ObstacleParams* params_d_ = nullptr;
  std::uint8_t* cells_d_ = nullptr;
  std::uint8_t* staging_ = nullptr;
  std::size_t cells_n_ = 0;
  mutable costmap2d::DeviceCostmapView view_{};  // fused()'s statics
};

CostCuda* ObstaclesCost::cuda() {
  if (!cuda_) cuda_ = std::make_unique<ObstaclesCostCuda>(this);
  return cuda_.get();
}

}  // namespace mppi::plugins
