// iteration_graph.hpp - one iteration of the CUDA backend as a fixed list of
// kernels and copies on its streams, captured once into a CUDA graph and
// replayed (or, controller.cuda_graph false, enqueued again every time).
// The order and the branches are the graph's topology (see
// docs/architecture.md, "CUDA side of the ABI"):
//   for each of controller.iterations updates:
//     sample (unless drawn ahead) -> perturb (refresh block copied in the
//     first) -> clamp -> rollout -> [control terms on a side branch] -> costs
//     -> totals -> weights (separate kernel for K > 8192) -> update;
//     or with the fused kernels: perturb/sample_perturbed -> fused rollout
//     -> totals -> ...
//   gather of the recorded rollouts; the next replay's first noise on a
//   low-priority side branch; smooth -> clamp of the nominal sequence ->
//   finish (output block).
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
