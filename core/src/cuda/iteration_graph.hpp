// iteration_graph.hpp - one iteration of the CUDA backend: a fixed list of
// kernels and copies on its streams, captured once into a CUDA graph at
// creation and replayed by every iterate() (controller.cuda_graph false:
// enqueued again every time, the same work):
//   for each of controller.iterations updates:
//     sampler->enqueue_sample         eps (T x nu x Kp); with a counter-based sampler the
//                                      first update's noise was drawn by the previous replay
//     perturb                          v = u + eps (rollout 0: u); zeroes the costs, control
//                                      constants; the first copies the refresh block (IterationBlocks,
//                                      plugin values) from mapped pinned memory
//     dynamics->enqueue_clamp          project v
//     dynamics->enqueue_rollout        x (T+1 x nx x Kp)
//     | side branch: control_terms     c0_t + a du'R du + Ru_t'du per (t, k), beside (K > 8192):
//     costs[c]->enqueue_cost           per-step state costs (double, no atomics)
//   (controller.cuda_fusion: the sampler writes v itself, and one dynamics
//   kernel clamps, rolls out, costs and adds the control terms)
//   (controller.cuda_fuse_costs: one dynamics kernel projects, rolls out and
//   adds every cost; the totals compute the control terms inline)
//   (a parameterisation: each update in theta space instead, cuda/param_path.hpp)
//     totals                           S_k = terminal + sum_t (cost + control terms), backwards;
//                                      K <= 8192: staged in shared memory with the control
//                                      terms, and its last block computes the weights (no
//                                      control terms or weights kernel)
//     temperature                      temperature: adaptive, separate path: one block bisects
//                                      log lambda towards the ESS target (staged: its last block)
//     weights                          exp(-(S_k - S_min)/lambda), block partial sums
//     update                           u_t += sum_k w_k (v_tk - u_t) / sum_k w_k, K in slices
//                                      of 8192 added in a fixed order by the last block of t
//   gather_rollouts                  visualize_rollouts > 0: the recorded lanes of x
//                                    (copied to pinned memory only by rollout_states())
//   | side branch: the sampler draws the next replay's first noise (counter-based samplers)
//   smoother->enqueue_smooth, dynamics->enqueue_clamp on u (1 lane)
//   finish                           restore u if every rollout was rejected, write the
//                                    output block to mapped pinned memory: the only host round trip
// (Where the device cannot map pinned memory, captured copies move the
// refresh and output blocks instead.) The kernels are the core's
// (kernels/launch.hpp) and the plugins' enqueue_*() calls.
#pragma once

#include <cuda_runtime.h>

#include <string>
#include <vector>

#include "cuda/cuda_check.hpp"
#include "cuda/iteration_blocks.hpp"
#include "cuda/launch_plan.hpp"
#include "cuda/stage_events.hpp"
#include "cuda/update_buffers.hpp"
#include "mppi/optimizer.hpp"
#include "optimizer_internal.hpp"

namespace mppi::cuda_backend {

struct ParamBuffers;  // cuda/param_path.hpp

/// Everything the work of one iteration reads (owned by the optimizer).
struct IterationInputs {
  const PipelinePlugins* plugins = nullptr;
  const ProblemSetup* ps = nullptr;
  const LaunchPlan* plan = nullptr;
  const UpdateBuffers* buf = nullptr;
  const RefreshBlock* refresh = nullptr;
  const OutputBlock* out = nullptr;
  const StageEvents* events = nullptr;
  const std::vector<DeviceBatch>* batches = nullptr;  ///< one per update (they differ by the IterationBlock)
  DeviceBatch seq_batch;   ///< the nominal sequence: one lane
  DeviceBatch next_batch;  ///< the next replay's first update (noise drawn ahead)
  FusedCost fcost;         ///< the fused rollout's cost (plan->fused_rollout)
  FusedControl fctl;       ///< the control terms a fused rollout adds
  FusedCostList fcosts;    ///< every cost of the pipeline (plan->fused_costs)
  const ParamBuffers* par = nullptr;  ///< a parameterisation's theta path (param_path.hpp); null: u is sampled
};

class IterationGraph {
 public:
  IterationGraph() = default;
  IterationGraph(const IterationGraph&) = delete;
  IterationGraph& operator=(const IterationGraph&) = delete;
  /// Destroys the graph, waits for the streams and destroys them.
  ~IterationGraph();

  /// The streams (the chain and the control terms at the greatest priority,
  /// the noise drawn ahead at the least) and the events of the branches.
  bool create(const CudaCheck& check, std::string* error);
  cudaStream_t stream() const { return stream_; }

  /// The work of one iteration on the streams. With `validate` (the ungraphed
  /// pass at creation), a check and a wait after every stage, so that a
  /// faulting kernel is reported by stage.
  bool enqueue(const IterationInputs& in, bool validate, std::string* error) const;
  /// Captures enqueue() into the graph, instantiates and uploads it.
  bool capture(const IterationInputs& in, std::string* error);
  /// The noise of this replay's first update when the previous replay did
  /// not draw it ahead: the refresh block, then the sampler, on the stream
  /// before the graph.
  void enqueue_noise_first(const IterationInputs& in) const;
  /// Replays the graph on the stream (not waited for).
  cudaError_t launch() const { return cudaGraphLaunch(exec_, stream_); }
  /// Destroys the graph (it holds kernels of plugin libraries).
  void destroy_graph();
  /// Waits for every stream.
  void synchronize() const;

 private:
  template <bool kCtl>
  void enqueue_totals(const IterationInputs& in, int it) const;
  /// One update `it` in theta space (in.par; param_path.cpp), in place of the loop body of enqueue().
  bool enqueue_parameterized_update(const IterationInputs& in, int it, bool validate, std::string* error) const;

  CudaCheck check_;
  cudaStream_t stream_ = nullptr;
  cudaStream_t side_ = nullptr;    // side branch: the control terms
  cudaEvent_t ev_fork_ = nullptr, ev_join_ = nullptr;
  cudaStream_t ahead_ = nullptr;   // second side branch: the noise drawn ahead
  cudaEvent_t ev_pfork_ = nullptr, ev_pjoin_ = nullptr;
  cudaGraph_t graph_ = nullptr;
  cudaGraphExec_t exec_ = nullptr;
};

}  // namespace mppi::cuda_backend
