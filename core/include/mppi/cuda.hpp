// mppi/cuda.hpp - the device side of the plugin interfaces.
//
// This header compiles without CUDA: streams travel as opaque pointers
// (cudaStream_t is a pointer type). A plugin with a GPU implementation returns
// a non-null object from its kind's cuda() accessor; the core captures the
// calls below into one CUDA graph per pipeline and replays it every iteration.
//
// Rules for enqueue_*() (they run during stream capture):
//  * only kernel launches and cudaMemcpyAsync/cudaMemsetAsync on `stream`;
//    no allocation, no synchronisation, no host reads of device data;
//  * every per-iteration value must be read from device memory (graph
//    arguments are frozen at capture): the core's IterationBlock, or a
//    plugin-owned device buffer refreshed by a copy the plugin enqueues in
//    enqueue_refresh() from pinned host memory it writes in set_*();
//  * buffers are SoA with stride = padded K: element (t, i, k) at
//    ptr[(t * dim + i) * stride + k];
//  * no float atomics in reductions (results must not depend on scheduling).
// Libraries with CUDA code link the shared CUDA runtime (mppi_add_plugin does).
#pragma once

#include <cstdint>

namespace mppi {

using CudaStream = void*;  ///< a cudaStream_t

inline constexpr int kMaxStateDim = 32;
inline constexpr int kMaxControlDim = 16;

/// Per-iteration values owned by the core, resident on the device and
/// refreshed by a captured copy at the start of every replay.
struct IterationBlock {
  std::uint64_t iteration;       ///< noise counter
  std::uint64_t seed;
  float x0[kMaxStateDim];        ///< current state estimate
};

struct DeviceBatch {
  int rollouts = 0;   ///< K (active)
  int stride = 0;     ///< padded K
  int horizon = 0;    ///< T
  float dt = 0.f;
  int nx = 0, nu = 0;
  const IterationBlock* iter = nullptr;  ///< device pointer
};

class DynamicsCuda {
 public:
  virtual ~DynamicsCuda() = default;
  /// Project applied controls v (T x nu x stride) onto the feasible set in place.
  virtual void enqueue_clamp(const DeviceBatch& b, float* v, CudaStream stream) = 0;
  /// x (T+1 x nx x stride): x[0] = iter->x0, x[t+1] = x[t] + f(x[t], v[t]) dt.
  virtual void enqueue_rollout(const DeviceBatch& b, const float* v, float* x, CudaStream stream) = 0;
};

class CostCuda {
 public:
  virtual ~CostCuda() = default;
  /// Host-side, before each replay (not captured): upload what changed (e.g. map cells).
  virtual void before_replay(CudaStream stream) { (void)stream; }
  /// Captured: refresh the plugin's device copy of its per-iteration values.
  virtual void enqueue_refresh(CudaStream stream) { (void)stream; }
  /// Captured: out(t, k) += weight * q(x[t+1], v[t]) for t < T (T x stride),
  /// terminal(k) += weight * phi(x[T]).
  virtual void enqueue_cost(const DeviceBatch& b, const float* x, const float* v, float weight,
                            float* out, float* terminal, CudaStream stream) = 0;
};

class SamplerCuda {
 public:
  virtual ~SamplerCuda() = default;
  /// Captured: eps (T x nu x stride) drawn for (seed, iteration, rollout, step),
  /// bit-identical to the CPU path.
  virtual void enqueue_sample(const DeviceBatch& b, float* eps, CudaStream stream) = 0;
};

class SmootherCuda {
 public:
  virtual ~SmootherCuda() = default;
  /// Captured: smooth the nominal sequence u (T x nu, contiguous per step) in
  /// place; `history` (H x nu) holds the last executed controls, oldest first.
  virtual void enqueue_smooth(float* u, int horizon, int nu, const float* history, int history_len,
                              CudaStream stream) = 0;
};

}  // namespace mppi
