// mppi/optimizer.hpp - the MPPI update (the paper's Algorithm 1).
//
// One Optimizer per pipeline; all buffers are allocated in create(). A
// control cycle is:   u0 = opt.iterate(x0);  (send u0)  opt.shift();
// iterate() runs `controller.iterations` updates (sample, clamp, roll out,
// cost, weights, update), then the smoother, and returns u_0. It does not
// allocate, lock or log. Results are bit-identical for a given seed whatever
// the thread count (fixed 32-lane rollout blocks, fixed-order reductions,
// costs summed in double), and the CUDA backend draws the same noise.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/parameterization.hpp"
#include "mppi/sampler.hpp"
#include "mppi/settings.hpp"
#include "mppi/smoother.hpp"

namespace mppi {

class VoxelGrid;

inline constexpr int kBlockLanes = 32;  ///< rollouts per CPU block (independent of threads)

struct WeightedCost {
  std::shared_ptr<Cost> cost;
  double weight = 1.0;
};

/// The plugins an optimizer works with (already initialised). The shared_ptrs
/// keep the plugin libraries alive for as long as the optimizer lives.
struct PipelinePlugins {
  std::shared_ptr<Dynamics> dynamics;
  std::shared_ptr<Sampler> sampler;
  std::shared_ptr<Smoother> smoother;  ///< may be null (no smoothing)
  std::vector<WeightedCost> costs;
  VoxelGrid* map = nullptr;            ///< for the CUDA backend's map upload; may be null
  /// may be null: the optimizer samples u itself (as with `direct`)
  std::shared_ptr<Parameterization> parameterization;
};

/// Milliseconds spent in each stage of the last iterate() (summed over its
/// iterations). CPU: steady clock; CUDA: events.
struct StageTimes {
  double sample = 0, rollout = 0, cost = 0, update = 0, smooth = 0, total = 0;
};

struct OptimizerDiagnostics {
  double effective_sample_size = 0;  ///< 1 / sum w_k^2
  /// Temperature of the last update's weights: controller.lambda, or the one
  /// temperature: adaptive chose (0 before the first update).
  double lambda = 0;
  double min_cost = 0;               ///< S_min
  double mean_cost = 0;              ///< over finite costs
  int rejected = 0;                  ///< rollouts with NaN/inf cost in the last iteration (zero weight)
  std::uint64_t rejected_total = 0;  ///< since create()
  bool all_rejected = false;         ///< every rollout non-finite: previous command held
  std::uint64_t iteration = 0;       ///< noise counter (increments per update)
  /// CUDA backend: reference paths longer than controller.reference_path_capacity
  /// since create() (the device kept their first poses; CPU costs read the whole path).
  std::uint64_t path_truncated = 0;
};

/// Bytes the optimizer's rollout buffers need for these settings and state /
/// control sizes (noise K x T x nu, states K x (T+1) x nx, per-rollout costs
/// and weights, per-step weights with cost_to_go, recorded rollouts), an
/// estimate made before anything is allocated. Overflow-safe (saturates).
std::uint64_t estimate_optimizer_bytes(const ControllerSettings& settings, int nx, int nu);
/// The most estimate_optimizer_bytes() may be: half the machine's physical
/// memory (sysconf), or the environment variable MPPI_MAX_BUFFER_BYTES when
/// set to a positive number of bytes.
std::uint64_t optimizer_memory_limit();
/// Checks the estimate against the limit; on failure one line with both
/// numbers and the likely fix in *error. Optimizer::create() checks it for
/// the CPU backend (host memory) before allocating; the CUDA backend reports
/// the device allocation that fails.
bool check_optimizer_memory(const ControllerSettings& settings, int nx, int nu, std::string* error);

class Optimizer {
 public:
  /// Checks sizes (dynamics nu vs sampler covariance, cost expectations),
  /// settings (K, T >= 1, dt, lambda, nu > 0), Sigma positive definite, and
  /// the backend ("cuda" needs every hot-path plugin to offer cuda(): the
  /// message names the one that does not; "auto" falls back to CPU with a log
  /// line). Returns null with one line in *error on failure.
  static std::unique_ptr<Optimizer> create(const ControllerSettings& settings,
                                           const PipelinePlugins& plugins, std::string* error,
                                           Logger* logger = nullptr);
  virtual ~Optimizer() = default;

  virtual Backend backend() const = 0;
  virtual int rollouts() const = 0;
  virtual int horizon() const = 0;
  virtual int nx() const = 0;
  virtual int nu() const = 0;

  /// Sets the nominal sequence to the tail-init value at every step (or to
  /// u_init, T x nu, when given) and clears the executed-control history.
  virtual void reset(const float* u_init = nullptr) = 0;
  /// Forwards the reference to every cost (and to the device when on CUDA:
  /// the reference into every IterationBlock, Reference::path, when its
  /// path_version changed, into DeviceBatch::path before the next replay).
  virtual void set_reference(const Reference& ref) = 0;
  /// Tells the optimizer that the map (PipelinePlugins::map) changed; call it
  /// before the next iterate() (the executive does, core/src/map_watch.hpp).
  /// CUDA: uploads the cells changed since the last upload
  /// (VoxelGrid::changes()) to the device copy, then clears the change list;
  /// without this call the device keeps the cells it has. CPU: nothing to do
  /// (the costs read the grid itself).
  virtual void map_changed() {}

  /// One control step from x0 (nx values). Returns u_0 (nu values, valid
  /// until the next call). Hot path.
  virtual const float* iterate(const float* x0) = 0;
  /// Records u_0 as executed, shifts the sequence by one and re-initialises
  /// the last entry (tail_init).
  virtual void shift() = 0;

  /// Nominal (optimal) control sequence, T x nu, contiguous per step.
  virtual const float* nominal_controls() const = 0;
  /// States of the nominal sequence rolled out from the last x0, (T+1) x nx.
  /// Computed on demand (not hot path).
  virtual const float* nominal_states() = 0;
  /// Normalised weights of the last update (K values). CUDA: copied on demand.
  virtual const std::vector<double>& weights() = 0;
  /// Total costs S_k of the last update (K values). CUDA: copied on demand.
  virtual const std::vector<double>& costs() = 0;
  virtual const OptimizerDiagnostics& diagnostics() const = 0;
  virtual const StageTimes& last_times() const = 0;

  /// Recorded subsample of the sampled rollouts (controller.visualize_rollouts
  /// = N > 0): N x (T+1) x nx states, contiguous per rollout (then per step),
  /// rollout r being sampled rollout floor(r K / N) (fixed at create()) of the
  /// last update of the last iterate(). Sets *count = N; null and 0 when off.
  /// CPU: copied from the rollout blocks while they run. CUDA: gathered on the
  /// device inside the graph, copied to pinned host memory by this call only.
  /// Valid until the next iterate(). Not hot path.
  virtual const float* rollout_states(int* count) {
    if (count) *count = 0;
    return nullptr;
  }
};

}  // namespace mppi
