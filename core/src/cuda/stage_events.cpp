#include "cuda/stage_events.hpp"

namespace mppi::cuda_backend {

StageEvents::~StageEvents() {
  for (cudaEvent_t e : events_)
    if (e) cudaEventDestroy(e);
}

bool StageEvents::create(int iterations, const CudaCheck& check, std::string* error) {
  iterations_ = iterations;
  events_.assign(2 + 4 * iterations, nullptr);
  for (auto& ev : events_)
    if (!check(cudaEventCreate(&ev), "creating events", error)) return false;
  return true;
}

void StageEvents::record(int i, cudaStream_t stream) const {
  if (events_.empty()) return;
  // Inside a capture a plain cudaEventRecord only expresses a dependency;
  // an event node that records at replay time needs the External flag.
  cudaStreamCaptureStatus cs = cudaStreamCaptureStatusNone;
  cudaStreamIsCapturing(stream, &cs);
  if (cs == cudaStreamCaptureStatusActive)
    cudaEventRecordWithFlags(events_[i], stream, cudaEventRecordExternal);
  else
    cudaEventRecord(events_[i], stream);
}

void StageEvents::read(StageTimes* t) const {
  StageTimes st;
  auto el = [&](int a, int b) {
    float ms = 0.f;
    cudaEventElapsedTime(&ms, events_[a], events_[b]);
    return static_cast<double>(ms);
  };
  for (int it = 0; it < iterations_; ++it) {
    const int base = 4 * it;
    st.sample += el(base == 0 ? 0 : base, 1 + base);
    st.rollout += el(1 + base, 2 + base);
    st.cost += el(2 + base, 3 + base);
    st.update += el(3 + base, 4 + base);
  }
  st.smooth = el(4 * iterations_, 1 + 4 * iterations_);
  cudaGetLastError();  // a failed timing query must not look like a later stage's error
  const double total = t->total;
  *t = st;
  t->total = total;
}

}  // namespace mppi::cuda_backend
