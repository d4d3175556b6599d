// mppi/cuda.hpp - the device side of the plugin interfaces.
//
// This header compiles without CUDA: streams travel as opaque pointers
// (cudaStream_t is a pointer type). A plugin with a GPU implementation returns
// a non-null object from its kind's cuda() accessor; the core captures the
// calls below into one CUDA graph per pipeline and replays it every iteration
// (see docs/architecture.md, "CUDA side of the ABI").
//
// Rules for enqueue_*() (they run during stream capture, once, at creation):
//  * only kernel launches and cudaMemcpyAsync/cudaMemsetAsync on `stream`;
//    no allocation, no synchronisation, no host reads of device data;
//  * graph arguments are frozen at capture: every per-iteration value must be
//    read from device memory: the core's IterationBlock (iteration counter,
//    seed, x0, reference), or a plugin-owned device buffer refreshed by a copy
//    the plugin enqueues in enqueue_refresh() from pinned host memory it writes
//    in before_replay() (a captured copy from pinned memory reads the host
//    bytes at replay time);
//  * buffers are SoA with stride = padded K: element (t, i, k) at
//    ptr[(t * dim + i) * stride + k]; lanes k >= rollouts are ignored by the
//    core (a kernel may skip them or compute them, never fault on them);
//  * no float atomics in reductions (results must not depend on scheduling);
//  * device memory is allocated in prepare() (below), never in enqueue_*().
// Libraries with CUDA code link the shared CUDA runtime (mppi_add_plugin does),
// so every library sees the same context, stream and graph.
#pragma once

#include <cstdint>
#include <string>

namespace mppi {

using CudaStream = void*;  ///< a cudaStream_t

inline constexpr int kMaxStateDim = 32;
inline constexpr int kMaxControlDim = 16;

/// The reference on the device (a POD mirror of mppi::Reference).
struct DeviceReference {
  float position[3];       ///< current goal [m]
  float yaw;               ///< desired heading [rad]
  float next_position[3];  ///< the goal after this one
  float max_speed;         ///< mission v_max [m/s]
  std::int32_t goal_index;
  std::int32_t landing;    ///< 1 on the final landing leg
};

/// Per-iteration values owned by the core, resident on the device and
/// refreshed by a captured copy from pinned host memory at the start of every
/// replay. With controller.iterations > 1 the core keeps one block per inner
/// iteration (DeviceBatch::iter points at the one of the running update).
struct IterationBlock {
  std::uint64_t iteration;       ///< noise counter of this update
  std::uint64_t seed;            ///< run seed
  float x0[kMaxStateDim];        ///< current state estimate
  DeviceReference reference;     ///< what the costs track this cycle
};

/// The controller's voxel map as the device sees it (VoxelGrid layout:
/// index = (iz * ny + iy) * nx + ix; free 0, occupied 1, unknown -1). The core
/// owns the device copy and uploads only the cells that changed
/// (VoxelGrid::changes()) before each replay; `cells` is null without a map.
struct DeviceMap {
  const std::int8_t* cells = nullptr;  ///< device pointer, nx*ny*nz bytes
  int size[3] = {0, 0, 0};
  float origin[3] = {0, 0, 0};
  float inv_resolution[3] = {1, 1, 1};
  std::int8_t outside = 0;             ///< value returned outside the grid
};

struct DeviceBatch {
  int rollouts = 0;   ///< K (active)
  int stride = 0;     ///< padded K
  int horizon = 0;    ///< T
  float dt = 0.f;
  int nx = 0, nu = 0;
  const IterationBlock* iter = nullptr;  ///< device pointer
  DeviceMap map;                         ///< the controller's map on the device
};

/// Host-side hooks shared by every device half.
class CudaPart {
 public:
  virtual ~CudaPart() = default;
  /// Once, before capture (not captured): allocate device buffers for the
  /// batch sizes of `b` and upload constant data. Return false with a
  /// one-line reason (e.g. out of device memory) on failure.
  virtual bool prepare(const DeviceBatch& b, std::string* error) { (void)b; (void)error; return true; }
  /// Host-side, before each replay (not captured, must not allocate, lock or
  /// synchronise): write per-iteration values into pinned host memory.
  virtual void before_replay(CudaStream stream) { (void)stream; }
  /// Captured: copy the per-iteration values written in before_replay() to
  /// the plugin's device buffers.
  virtual void enqueue_refresh(CudaStream stream) { (void)stream; }
};

class DynamicsCuda : public CudaPart {
 public:
  /// Captured: project applied controls v (T x nu x stride) onto the feasible set in place.
  virtual void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) = 0;
  /// Captured: x (T+1 x nx x stride): x[0] = iter->x0, x[t+1] = x[t] + f(x[t], v[t]) dt.
  virtual void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) = 0;
};

class CostCuda : public CudaPart {
 public:
  /// Captured: out(t, k) += weight * q(x[t+1], v[t]) for t < T (T x stride,
  /// double), terminal(k) += weight * phi(x[T]). The core zeroes both first
  /// and launches the costs one after the other on one stream (no atomics).
  virtual void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight,
                            double* out, double* terminal, CudaStream stream) = 0;
};

class SamplerCuda : public CudaPart {
 public:
  /// Captured: eps (T x nu x stride) drawn for (seed, iteration, rollout, step)
  /// from b.iter, the same numbers as the CPU path (mppi/philox.hpp).
  virtual void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) = 0;
};

class SmootherCuda : public CudaPart {
 public:
  /// Captured: smooth the nominal sequence u (T x nu, contiguous per step,
  /// device) in place. `history` (capacity x nu, device) holds the last
  /// executed controls, oldest first; how many are valid (0..capacity) is
  /// read at replay time from the device int `*history_len` (it grows after
  /// a reset, so it cannot be a frozen graph argument).
  virtual void enqueue_smooth(float* u, int horizon, int nu, const float* history,
                              const int* history_len, int history_capacity, CudaStream stream) = 0;
};

}  // namespace mppi
