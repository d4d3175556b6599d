#include "cuda/iteration_graph.hpp"

#include <algorithm>

#include "cuda/kernels/launch.hpp"

namespace mppi::cuda_backend {

namespace {

TemperatureArgs temperature_args(const ProblemSetup& ps) {
  return TemperatureArgs{ps.adaptive, ps.ess_goal, ps.log_lambda_lo, ps.log_lambda_hi, ps.temperature_steps};
}

}  // namespace

IterationGraph::~IterationGraph() {
  destroy_graph();
  if (ev_fork_) cudaEventDestroy(ev_fork_);
  if (ev_join_) cudaEventDestroy(ev_join_);
  if (ev_pfork_) cudaEventDestroy(ev_pfork_);
  if (ev_pjoin_) cudaEventDestroy(ev_pjoin_);
  synchronize();
  if (ahead_) cudaStreamDestroy(ahead_);
  if (side_) cudaStreamDestroy(side_);
  if (stream_) cudaStreamDestroy(stream_);
}

bool IterationGraph::create(const CudaCheck& check, std::string* error) {
  check_ = check;
  // The chain and the control terms at the greatest priority, the noise
  // drawn ahead at the least (its blocks must not delay the chain's).
  int least = 0, greatest = 0;
  cudaDeviceGetStreamPriorityRange(&least, &greatest);
  return check(cudaStreamCreateWithPriority(&stream_, cudaStreamNonBlocking, greatest), "creating the stream",
               error) &&
         check(cudaStreamCreateWithPriority(&side_, cudaStreamNonBlocking, greatest), "creating the side stream",
               error) &&
         check(cudaStreamCreateWithPriority(&ahead_, cudaStreamNonBlocking, least), "creating the side stream",
               error) &&
         check(cudaEventCreateWithFlags(&ev_fork_, cudaEventDisableTiming), "creating events", error) &&
         check(cudaEventCreateWithFlags(&ev_join_, cudaEventDisableTiming), "creating events", error) &&
         check(cudaEventCreateWithFlags(&ev_pfork_, cudaEventDisableTiming), "creating events", error) &&
         check(cudaEventCreateWithFlags(&ev_pjoin_, cudaEventDisableTiming), "creating events", error);
}

void IterationGraph::destroy_graph() {
  if (exec_) cudaGraphExecDestroy(exec_);
  if (graph_) cudaGraphDestroy(graph_);
  exec_ = nullptr;
  graph_ = nullptr;
}

void IterationGraph::synchronize() const {
  if (stream_) cudaStreamSynchronize(stream_);
  if (side_) cudaStreamSynchronize(side_);
  if (ahead_) cudaStreamSynchronize(ahead_);
}

void IterationGraph::enqueue_noise_first(const IterationInputs& in) const {
  in.refresh->enqueue_copy(stream_);
  in.plugins->sampler->cuda()->enqueue_sample((*in.batches)[0], in.buf->eps.get(), static_cast<void*>(stream_));
}

template <bool kCtl>
void IterationGraph::enqueue_totals(const IterationInputs& in, int it) const {
  const ProblemSetup& ps = *in.ps;
  const LaunchPlan& plan = *in.plan;
  const UpdateBuffers& b = *in.buf;
  const int K = ps.K, T = ps.T;
  if (plan.staged) {
    const WeightArgs wa{ps.lambda, temperature_args(ps), it == 0, b.w.get(), b.red.get(), b.counters.get() + T,
                        in.out->device_diag()};
    launch_totals_staged(kCtl, plan.staged_blocks, kStagedThreads, plan.staged_shmem, stream_, K, plan.S, T, ps.nu,
                         in.fctl, b.v.get(), b.cost.get(), b.term.get(), b.total.get(), b.partials(), wa);
  } else if (kCtl && plan.fused_costs) {
    launch_totals_inline_control(plan.nred, kThreads, stream_, K, plan.S, T, ps.nu, in.fctl, b.v.get(),
                                 b.cost.get(), b.term.get(), b.total.get(), b.partials());
  } else {
    launch_totals(kCtl, plan.nred, kThreads, stream_, K, plan.S, T, b.cost.get(), b.ctl.get(), b.term.get(),
                  b.total.get(), b.partials());
  }
}

bool IterationGraph::enqueue(const IterationInputs& in, bool validate, std::string* error) const {
  const PipelinePlugins& p = *in.plugins;
  const ProblemSetup& ps = *in.ps;
  const LaunchPlan& plan = *in.plan;
  const UpdateBuffers& b = *in.buf;
  const RefreshBlock& refresh = *in.refresh;
  const StageEvents& events = *in.events;
  const int K = ps.K, T = ps.T, nu = ps.nu, I = ps.iterations, S = plan.S;
  cudaStream_t s = stream_;
  void* vs = static_cast<void*>(s);
  auto stage_ok = [&](const std::string& stage) { return check_.stage(s, validate, stage, error); };
  events.record(0, s);
  // The refresh block: read by the first kernel from mapped pinned memory
  // when no kernel before it reads the block, else one captured copy.
  if (!plan.refresh_in_kernel) refresh.enqueue_copy(s);
  if (!stage_ok("refresh")) return false;
  const dim3 grid_kt((S + kThreads - 1) / kThreads, T);
  const int refresh_words = static_cast<int>(refresh.bytes() / sizeof(uint4));
  for (int it = 0; it < I; ++it) {
    if (in.par) {  // a parameterisation: the update in theta space (param_path.cpp)
      if (!enqueue_parameterized_update(in, it, validate, error)) return false;
      continue;
    }
    const DeviceBatch& batch = (*in.batches)[it];
    const bool copy_here = plan.refresh_in_kernel && it == 0;
    const uint4* rsrc = copy_here ? static_cast<const uint4*>(refresh.mapped()) : nullptr;
    uint4* rdst = reinterpret_cast<uint4*>(refresh.device());
    const int rn = copy_here ? refresh_words : 0;
    if (plan.fused_sample) {
      // The control constants (and the zeroing) first: they need no noise,
      // and the sampler reads the refresh block this kernel copies.
      if (plan.fused_rollout || plan.fused_costs)  // only the control constants are left
        launch_perturb(dim3(1, T), 32, s, K, S, nu, ps.nominal_rollout, false, false, nullptr, b.u.get(), b.v.get(),
                       b.cost.get(), b.term.get(), b.ct.get(), b.Ru.get(), b.c0.get(), rsrc, rdst, rn);
      else
        launch_perturb(grid_kt, kThreads, s, K, S, nu, ps.nominal_rollout, false, true, nullptr, b.u.get(),
                       b.v.get(), b.cost.get(), b.term.get(), b.ct.get(), b.Ru.get(), b.c0.get(), rsrc, rdst, rn);
      if (!stage_ok("perturb")) return false;
      p.sampler->cuda()->enqueue_sample_perturbed(batch, b.u.get(), ps.nominal_rollout, b.v.get(), vs);
      if (!stage_ok("sample (" + p.sampler->instance_name() + ")")) return false;
    } else {
      // With plan.presample the first update's noise was drawn by the
      // previous replay (or enqueue_noise_first()); later updates draw theirs here.
      if (!(plan.presample && it == 0)) {
        p.sampler->cuda()->enqueue_sample(batch, plan.presample ? b.eps.get() : b.v.get(), vs);
        if (!stage_ok("sample (" + p.sampler->instance_name() + ")")) return false;
      }
      launch_perturb(grid_kt, kThreads, s, K, S, nu, ps.nominal_rollout, true,
                     !plan.fused_rollout && !plan.fused_costs, plan.presample ? b.eps.get() : nullptr, b.u.get(),
                     b.v.get(), b.cost.get(), b.term.get(), b.ct.get(), b.Ru.get(), b.c0.get(), rsrc, rdst, rn);
      if (!stage_ok("perturb")) return false;
    }
    events.record(1 + 4 * it, s);
    if (plan.fused_rollout) {
      // Clamp, rollout, cost and control terms in the dynamics' kernel.
      p.dynamics->cuda()->enqueue_fused_rollout(batch, b.v.get(), in.fcost, p.costs[0].weight, in.fctl,
                                                b.cost.get(), b.term.get(), plan.vis_n > 0 ? b.x.get() : nullptr, vs);
      if (!stage_ok("rollout with cost (fused: " + p.dynamics->instance_name() + " + " +
                    p.costs[0].cost->instance_name() + ")"))
        return false;
      events.record(2 + 4 * it, s);
      enqueue_totals<false>(in, it);
      if (!stage_ok("totals")) return false;
    } else if (plan.fused_costs) {
      // Projection, rollout and every cost in the dynamics' kernel (states
      // stored, step and terminal costs zeroed there); the totals add the
      // control terms of the projected v.
      p.dynamics->cuda()->enqueue_rollout_costs(batch, b.v.get(), in.fcosts, b.x.get(), b.cost.get(), b.term.get(),
                                                vs);
      if (!stage_ok("rollout with every cost (fused: " + p.dynamics->instance_name() + ")")) return false;
      events.record(2 + 4 * it, s);
      enqueue_totals<true>(in, it);
      if (!stage_ok(plan.staged ? "totals and weights" : "totals")) return false;
    } else {
      p.dynamics->cuda()->enqueue_clamp(batch, b.v.get(), vs);
      if (!stage_ok("clamp (" + p.dynamics->instance_name() + ")")) return false;
      p.dynamics->cuda()->enqueue_rollout(batch, b.v.get(), b.x.get(), vs);
      if (!stage_ok("rollout (" + p.dynamics->instance_name() + ")")) return false;
      events.record(2 + 4 * it, s);
      // Side branch: the control terms need only the clamped v; they run
      // beside the costs and join before the totals. (Beside the rollout
      // they delayed it: their many blocks took the multiprocessors first.)
      // (Staged totals add the control terms themselves.)
      if (!plan.staged) {
        cudaEventRecord(ev_fork_, s);
        cudaStreamWaitEvent(side_, ev_fork_, 0);
        launch_control_terms(grid_kt, kThreads, side_, K, S, nu, in.fctl, b.v.get(), b.ctl.get());
        cudaEventRecord(ev_join_, side_);
        if (!stage_ok("control terms") ||
            (validate && !check_(cudaStreamSynchronize(side_), "stage 'control terms'", error)))
          return false;
      }
      for (auto& c : p.costs) {
        c.cost->cuda()->enqueue_cost(batch, b.x.get(), b.v.get(), c.weight, b.cost.get(), b.term.get(), vs);
        if (!stage_ok("cost (" + c.cost->instance_name() + ")")) return false;
      }
      if (!plan.staged) cudaStreamWaitEvent(s, ev_join_, 0);
      enqueue_totals<true>(in, it);
      if (!stage_ok(plan.staged ? "totals and weights" : "totals")) return false;
    }
    events.record(3 + 4 * it, s);
    if (!plan.staged) {
      if (ps.adaptive) {
        launch_temperature(kThreads, s, K, plan.nred, temperature_args(ps), b.total.get(), b.partials(),
                           b.red.get());
        if (!stage_ok("adaptive temperature")) return false;
      }
      launch_weights(plan.nred, kThreads, s, K, plan.nred, ps.lambda, ps.adaptive, it == 0, b.total.get(),
                     b.w.get(), b.partials(), b.red.get(), b.counters.get() + T, in.out->device_diag());
      if (!stage_ok("weights")) return false;
    }
    if (nu <= 4)
      launch_update(4, dim3(T, plan.chunks), plan.update_threads, s, K, S, nu, kUpdateChunk, b.w.get(), b.v.get(),
                    b.u.get(), b.keep.get(), b.red.get(), b.upart.get(), b.counters.get());
    else
      launch_update(kMaxControlDim, dim3(T, plan.chunks), kThreads, s, K, S, nu, kUpdateChunk, b.w.get(),
                    b.v.get(), b.u.get(), b.keep.get(), b.red.get(), b.upart.get(), b.counters.get());
    if (!stage_ok("update")) return false;
    events.record(4 + 4 * it, s);
  }
  if (plan.presample) {
    // Side branch (low priority): the next replay's first noise
    // (IterationBlock I), drawn while the smoother and the finish run on
    // a nearly idle card; joined at the end of the graph.
    cudaEventRecord(ev_pfork_, s);
    cudaStreamWaitEvent(ahead_, ev_pfork_, 0);
    p.sampler->cuda()->enqueue_sample(in.next_batch, b.eps.get(), static_cast<void*>(ahead_));
    cudaEventRecord(ev_pjoin_, ahead_);
    if (!stage_ok("sample ahead (" + p.sampler->instance_name() + ")") ||
        (validate && !check_(cudaStreamSynchronize(ahead_), "stage 'sample ahead'", error)))
      return false;
  }
  if (plan.vis_n > 0) {
    // States of the last update's rollouts: x is not written after the loop.
    const long long n = static_cast<long long>(plan.vis_n) * (T + 1) * ps.nx;
    const int grid = static_cast<int>(std::min<long long>((n + kThreads - 1) / kThreads, 1024));
    launch_gather_rollouts(grid, kThreads, s, plan.vis_n, T + 1, ps.nx, S, b.vis_idx.get(), b.x.get(),
                           b.vis.get());
    if (!stage_ok("gather of the recorded rollouts")) return false;
  }
  if (p.smoother) {
    p.smoother->cuda()->enqueue_smooth(b.u.get(), T, nu, b.hist.get(), b.hist_len.get(), ps.history_length, vs);
    if (!stage_ok("smooth (" + p.smoother->instance_name() + ")")) return false;
  }
  p.dynamics->cuda()->enqueue_clamp(in.seq_batch, b.u.get(), vs);
  if (!stage_ok("clamp of the nominal sequence")) return false;
  // The output block: written to mapped pinned memory by finish itself, or copied.
  launch_finish(1, kThreads, s, T, nu, b.keep.get(), b.u.get(), in.out->device_diag(), in.out->device_u(),
                in.out->mapped());
  in.out->enqueue_copy(s);
  if (!stage_ok("finish")) return false;
  events.record(1 + 4 * I, s);
  if (plan.presample) cudaStreamWaitEvent(s, ev_pjoin_, 0);  // the noise drawn ahead, for the next replay
  return true;
}

bool IterationGraph::capture(const IterationInputs& in, std::string* error) {
  if (!check_(cudaStreamBeginCapture(stream_, cudaStreamCaptureModeThreadLocal), "beginning the capture", error))
    return false;
  std::string why;
  const bool enq = enqueue(in, false, &why);
  cudaGraph_t g = nullptr;
  const cudaError_t ce = cudaStreamEndCapture(stream_, &g);
  graph_ = g;
  if (!enq) {
    *error = why;
    return false;
  }
  return check_(ce, "capturing the iteration graph", error) &&
         check_(cudaGraphInstantiate(&exec_, graph_, 0), "instantiating the iteration graph", error) &&
         check_(cudaGraphUpload(exec_, stream_), "uploading the graph", error);
}

}  // namespace mppi::cuda_backend
