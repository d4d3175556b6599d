#include "cuda/launch_plan.hpp"

#include <algorithm>

#include "cuda/kernels/types.hpp"

namespace mppi::cuda_backend {

LaunchPlan LaunchPlan::for_problem(const ProblemSetup& ps) {
  LaunchPlan p;
  const int K = ps.K, T = ps.T;
  p.K = K;
  p.S = ps.Kp;
  p.T = T;
  p.nred = std::min((K + kThreads - 1) / kThreads, kMaxRedBlocks);
  // Staged totals (weights folded in) for small K when T x kTile doubles fit shared memory.
  p.staged_shmem = sizeof(double) * static_cast<std::size_t>(T) * kTile;
  p.staged = K <= kStagedMaxK && p.staged_shmem <= kStagedMaxShared;
  p.staged_blocks = (K + kTile - 1) / kTile;
  p.nparts = std::max(p.nred, p.staged ? p.staged_blocks : 1);
  p.chunks = (K + kUpdateChunk - 1) / kUpdateChunk;
  // 512 threads for one slice of 2048 .. 8192 rollouts: fewer rollouts per
  // thread (measured on the H200: -1 us at K = 2700, +1 us at K = 256); with
  // several slices 256 (at K = 131,072 512 threads made the update 45 us slower:
  // fewer resident warps).
  p.update_threads = K >= 2048 && p.chunks == 1 ? kMaxUpdateThreads : kThreads;
  p.vis_n = static_cast<int>(ps.vis_index.size());
  return p;
}

}  // namespace mppi::cuda_backend
