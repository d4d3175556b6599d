// stage_events.hpp - per-stage device times of one replay
// (controller.cuda_stage_events): CUDA events recorded between the stages,
// captured into the graph as event-record nodes, read after the replay into
// StageTimes.
#pragma once

#include <cuda_runtime.h>

#include <string>
#include <vector>

#include "cuda/cuda_check.hpp"
#include "mppi/optimizer.hpp"

namespace mppi::cuda_backend {

class StageEvents {
 public:
  StageEvents() = default;
  StageEvents(const StageEvents&) = delete;
  StageEvents& operator=(const StageEvents&) = delete;
  ~StageEvents();

  /// 2 + 4 * iterations events: the start, then per update the ends of
  /// sample, rollout, cost and update, then the end of the smoother.
  bool create(int iterations, const CudaCheck& check, std::string* error);
  bool enabled() const { return !events_.empty(); }
  /// Records event i on `stream` (an event node that records at replay time
  /// when `stream` is capturing). Nothing when disabled.
  void record(int i, cudaStream_t stream) const;
  /// The stage times of the last replay into *t (t->total kept).
  void read(StageTimes* t) const;

 private:
  int iterations_ = 0;
  std::vector<cudaEvent_t> events_;
};

}  // namespace mppi::cuda_backend
