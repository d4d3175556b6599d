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
//    seed, x0, reference) or the part's slice of the refresh block (the
//    refresh contract at CudaPart below);
//  * buffers are SoA with stride = padded K: element (t, i, k) at
//    ptr[(t * dim + i) * stride + k]; lanes k >= rollouts are ignored by the
//    core (a kernel may skip them or compute them, never fault on them);
//  * no float atomics in reductions (results must not depend on scheduling);
//  * device memory is allocated in prepare() (below), never in enqueue_*().
// Libraries with CUDA code link the shared CUDA runtime (mppi_add_plugin does),
// so every library sees the same context, stream and graph.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "mppi/types.hpp"

namespace mppi {

using CudaStream = void*;  ///< a cudaStream_t

inline constexpr int kMaxStateDim = 32;
inline constexpr int kMaxControlDim = 16;

/// The reference on the device (a POD mirror of mppi::Reference, written
/// by the core into every IterationBlock).
struct DeviceReference {
  float position[3];       ///< goal position [m]
  float orientation[4];    ///< goal orientation, quaternion x, y, z, w
  float yaw;               ///< heading of `orientation` [rad]
  float speed_limit;       ///< [m/s]
  std::int32_t goal_index;
  std::int32_t goal_orientation;  ///< 1: the goal's heading is to be reached
  std::int32_t path_size;  ///< poses of Reference::path in DeviceBatch::path (0: none)
  float extension[kReferenceExtensionSize];  ///< Reference::extension, same indices
};

/// The device mirror of a Reference (path_size as given; the core sets it to
/// what it uploaded).
inline DeviceReference make_device_reference(const Reference& ref) {
  DeviceReference r{};
  for (int a = 0; a < 3; ++a) r.position[a] = static_cast<float>(ref.goal.position[a]);
  for (int a = 0; a < 4; ++a) r.orientation[a] = static_cast<float>(ref.goal.orientation[a]);
  r.yaw = static_cast<float>(ref.goal.yaw());
  r.speed_limit = static_cast<float>(ref.speed_limit);
  r.goal_index = ref.goal_index;
  r.goal_orientation = ref.goal_orientation ? 1 : 0;
  r.path_size = ref.path_size;
  for (int i = 0; i < kReferenceExtensionSize; ++i) r.extension[i] = ref.extension[static_cast<std::size_t>(i)];
  return r;
}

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
/// owns the device copy and, when told by Optimizer::map_changed(), uploads
/// only the cells that changed (VoxelGrid::changes()) ahead of the next
/// replay; `cells` is null without a map.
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
  /// Reference::path on the device: iter->reference.path_size poses of 4 floats
  /// (x, y, z, yaw), uploaded by the core when Reference::path_version changes;
  /// null when controller.reference_path_capacity is 0.
  const float* path = nullptr;
  int path_capacity = 0;                 ///< poses the device buffer holds
};

/// The control terms of the MPPI cost on the device (core-owned, constant
/// over a run): R = lambda Sigma^-1 (scaled by control_cost_scale) in float
/// and double, a = (1 - 1/nu) / 2.
struct DeviceControlTerms {
  float R[kMaxControlDim * kMaxControlDim];
  double Rd[kMaxControlDim * kMaxControlDim];
  float a;
  int diagonal;  ///< R has no off-diagonal entries
};

/// What a fused rollout needs to add the core's control terms of step t
/// itself (mppi/cuda_fused.cuh, mppi::fused::control_term): device pointers,
/// valid for the optimizer's life; u, Ru and c0 are rewritten before every
/// update, so they are read at replay time.
struct FusedControl {
  const DeviceControlTerms* terms = nullptr;
  const float* u = nullptr;    ///< nominal sequence, T x nu
  const float* Ru = nullptr;   ///< R u_t, T x nu (float)
  const double* c0 = nullptr;  ///< 1/2 u_t'R u_t, T (double)
};

/// A cost that can be evaluated inside another part's rollout kernel
/// describes itself here (CostCuda::fused()). `key` names the header-only
/// device function and parameter layout (e.g. "mppi.my_cost/1");
/// a dynamics that compiled that header in accepts it in can_fuse().
struct FusedCost {
  const char* key = nullptr;        ///< null: this cost cannot be fused
  const void* params = nullptr;     ///< device pointer (refresh slice), read at replay time
  const void* statics = nullptr;    ///< host pointer to values frozen into the graph at capture
  std::size_t statics_bytes = 0;    ///< their size (checked by the dynamics)
};

/// The costs of a pipeline, in its order, for a dynamics that evaluates them
/// all in its rollout kernel (DynamicsCuda::enqueue_rollout_costs): each
/// cost's FusedCost (CostCuda::fused()) and the pipeline's weight of it.
inline constexpr int kMaxFusedCosts = 8;
struct FusedCostList {
  int count = 0;
  FusedCost cost[kMaxFusedCosts];
  double weight[kMaxFusedCosts] = {};
};

/// Host-side hooks shared by every device half.
///
/// The refresh contract (the one way a part's per-replay values reach its
/// kernels): a part whose kernels read values that change between replays
/// (an observer's estimate, reference-dependent tables) returns their size
/// from refresh_bytes(). Whoever drives the part - the core's optimizer, or a
/// test driving parts without it - lays out one refresh block
/// (mppi::CudaRefreshLayout, mppi/cuda_refresh.hpp: the driver's own values
/// first, then one 64-byte aligned slice per part), holds it twice, in
/// pinned host memory and in device memory, and
///  1. calls bind_refresh(host, device) with the part's slice of each, before
///     prepare() and again before every before_replay() (several drivers may
///     share one part; `device` does not change for one driver, so kernels
///     may take it as a frozen graph argument);
///  2. calls before_replay(), in which the part writes its values to `host`;
///  3. copies the whole block host to device once per replay, before the
///     first kernel that reads it (the core: inside its graph, one copy for
///     every part; a captured copy from pinned memory reads the host bytes at
///     replay time).
/// A part never allocates or copies its own per-replay buffers; prepare()
/// may fail when refresh_bytes() > 0 and no slice was bound.
class CudaPart {
 public:
  virtual ~CudaPart() = default;
  /// Once, before capture (not captured), after bind_refresh(): allocate
  /// device buffers for the batch sizes of `b` and upload constant data.
  /// Return false with a one-line reason (e.g. out of device memory) on failure.
  virtual bool prepare(const DeviceBatch& b, std::string* error) { (void)b; (void)error; return true; }
  /// Host-side, before each replay (not captured, must not allocate, lock or
  /// synchronise): write the per-replay values into the host slice.
  /// A part that owns a large device buffer which changes rarely (a costmap)
  /// may also enqueue cudaMemcpyAsync of its changed parts on `stream`, from
  /// pinned memory it allocated in prepare(): the core launches the replay on
  /// the same stream right after before_replay(), so the copies precede its
  /// kernels, and synchronises the stream before the next before_replay(), so
  /// the pinned source may be rewritten then.
  virtual void before_replay(CudaStream stream) { (void)stream; }
  /// The size in bytes of this part's per-replay values (0: none); constant
  /// for the part's life, read before bind_refresh().
  virtual std::size_t refresh_bytes() const { return 0; }
  /// This part's slice of the refresh block: `host` (pinned) to write in
  /// before_replay(), `device` for the kernels; both null when
  /// refresh_bytes() is 0.
  virtual void bind_refresh(void* host, const void* device) { (void)host; (void)device; }
};

class DynamicsCuda : public CudaPart {
 public:
  /// Captured: project applied controls v (T x nu x stride) onto the feasible set in place.
  virtual void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) = 0;
  /// Captured: x (T+1 x nx x stride): x[0] = iter->x0, x[t+1] = x[t] + f(x[t], v[t]) dt.
  virtual void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) = 0;

  /// Optional fused path (docs/plugins.md, "Fused CUDA paths"): true when
  /// enqueue_fused_rollout() can evaluate `cost` (known by its key) inline.
  virtual bool can_fuse(const FusedCost& cost) const { (void)cost; return false; }
  /// Captured, only after can_fuse(cost): in one kernel, for every rollout,
  /// project v in place, roll out from iter->x0 and write
  ///   step(t, k) = weight * q(x[t+1], v[t]) + control_term(t, v[t])   (t < T),
  ///   terminal(k) = weight * phi(x[T]),
  /// overwriting both, with the arithmetic of enqueue_clamp(), enqueue_rollout(),
  /// the cost's enqueue_cost() and mppi::fused::control_term(). States are
  /// written to x (T+1 x nx x stride) only when x is not null.
  virtual void enqueue_fused_rollout(const DeviceBatch& b, float* v, const FusedCost& cost, double weight,
                                     const FusedControl& control, double* step, double* terminal, float* x,
                                     CudaStream stream) {
    (void)b; (void)v; (void)cost; (void)weight; (void)control; (void)step; (void)terminal; (void)x;
    (void)stream;
  }

  /// Optional fused path (docs/plugins.md, "Fused CUDA paths"): true when
  /// enqueue_rollout_costs() can evaluate every cost of `costs` (known by
  /// their keys) inline.
  virtual bool can_fuse_costs(const FusedCostList& costs) const { (void)costs; return false; }
  /// Captured, only after can_fuse_costs(costs): in one kernel, project v in
  /// place, roll out x (T+1 x nx x stride, always written) from iter->x0,
  /// zero step (T x stride) and terminal (K) for k < rollouts and add every
  /// cost of the list into them, in list order, with weight costs.weight[c]:
  /// the same doubles as enqueue_clamp(), enqueue_rollout() and each cost's
  /// enqueue_cost() launched one after the other on zeroed buffers (the core
  /// adds the control terms after).
  virtual void enqueue_rollout_costs(const DeviceBatch& b, float* v, const FusedCostList& costs, float* x,
                                     double* step, double* terminal, CudaStream stream) {
    (void)b; (void)v; (void)costs; (void)x; (void)step; (void)terminal; (void)stream;
  }
};

class CostCuda : public CudaPart {
 public:
  /// Captured: out(t, k) += weight * q(x[t+1], v[t]) for t < T (T x stride,
  /// double), terminal(k) += weight * phi(x[T]). The core zeroes both first
  /// and launches the costs one after the other on one stream (no atomics).
  virtual void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, double weight,
                            double* out, double* terminal, CudaStream stream) = 0;
  /// Optional: how a dynamics can evaluate this cost inside its rollout
  /// (valid after prepare() and bind_refresh()); key null = not fusable.
  virtual FusedCost fused() const { return {}; }
};

class SamplerCuda : public CudaPart {
 public:
  /// Captured: eps (T x nu x stride) drawn for (seed, iteration, rollout, step)
  /// from b.iter, the same numbers as the CPU path (mppi/philox.hpp).
  virtual void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) = 0;
  /// Optional: true when enqueue_sample()'s numbers depend only on b.iter's
  /// seed and iteration (and on values constant over the run: no per-replay
  /// refresh values, no state kept between replays). The core may then draw
  /// the next update's noise ahead, on a side branch of the graph while this
  /// update runs (the same numbers, off the critical path).
  virtual bool counter_based() const { return false; }
  /// Optional fused path: true when enqueue_sample_perturbed() is implemented.
  virtual bool can_sample_perturbed() const { return false; }
  /// Captured, only after can_sample_perturbed(): write the perturbed controls
  /// v(t, j, k) = eps + u(t, j) (float add) for k < rollouts, except lane 0
  /// when `nominal_rollout` and the padded lanes k in [rollouts, stride),
  /// which get u(t, j): the core's perturbation without storing eps first.
  virtual void enqueue_sample_perturbed(const DeviceBatch& b, const float* u, bool nominal_rollout, float* v,
                                        CudaStream stream) {
    (void)b; (void)u; (void)nominal_rollout; (void)v; (void)stream;
  }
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
