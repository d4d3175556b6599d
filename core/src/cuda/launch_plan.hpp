// launch_plan.hpp - how the CUDA backend runs one iteration for a problem:
// the grids of its reductions and update, the small-K staged totals, and
// which of the optional paths (fused kernels, noise drawn ahead, refresh
// block copied by the first kernel) are in use. Decided once at creation.
#pragma once

#include <cstddef>

#include "optimizer_internal.hpp"

namespace mppi::cuda_backend {

struct LaunchPlan {
  int K = 0, S = 0, T = 0;      ///< rollouts, stride (padded K), horizon
  int nred = 1;                 ///< blocks of the reductions over K (fixed by K only)
  bool staged = false;          ///< staged totals with the weights folded in (small K)
  std::size_t staged_shmem = 0; ///< their shared memory, T x kTile doubles
  int staged_blocks = 0;        ///< their grid
  int nparts = 1;               ///< entries of each partials buffer (the larger of the two grids)
  int chunks = 1;               ///< K slices of the update
  int update_threads = 256;     ///< block size of the update (nu <= 4)
  int vis_n = 0;                ///< recorded rollouts (visualize_rollouts)
  // Decided after the parts are prepared:
  bool fused_sample = false;    ///< the sampler writes v = u + eps itself
  bool fused_rollout = false;   ///< the dynamics rolls out and costs in one kernel
  bool fused_costs = false;     ///< the dynamics projects, rolls out (states stored) and adds every cost in one kernel
  bool presample = false;       ///< the next replay's first noise drawn on a side branch
  bool refresh_in_kernel = false;  ///< the first kernel copies the refresh block (no copy node)

  /// The sizes part of the plan (everything above the fused flags).
  static LaunchPlan for_problem(const ProblemSetup& ps);
  /// States x are stored (the separate kernels, or recorded rollouts).
  bool stores_states() const { return !fused_rollout || vis_n > 0; }
  /// The control terms have their own kernel (and buffer) on a side branch.
  /// (With fused_costs the totals compute them inline instead.)
  bool control_terms_kernel() const { return !fused_rollout && !fused_costs && !staged; }
};

}  // namespace mppi::cuda_backend
