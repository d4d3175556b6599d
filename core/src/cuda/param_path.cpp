// param_path.cpp - the theta-space updates of the CUDA backend (param_path.hpp).
#include "cuda/param_path.hpp"

#include "cuda/iteration_graph.hpp"
#include "cuda/kernels/launch.hpp"

namespace mppi::cuda_backend {

bool ParamBuffers::allocate(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes,
                            std::string* error) {
  P = ps.param_steps;
  const std::size_t n = static_cast<std::size_t>(P) * ps.nu;
  return theta.allocate(n, "theta (P x nu)", sizes, error) &&
         th.allocate(n * plan.S, "perturbed theta (P x nu x K)", sizes, error) &&
         keep.allocate(n, "theta copy", sizes, error) && anchor.allocate(ps.nu, "anchor", sizes, error) &&
         tail.allocate(ps.nu, "shift tail", sizes, error);
}

bool IterationGraph::enqueue_parameterized_update(const IterationInputs& in, int it, bool validate,
                                                  std::string* error) const {
  const PipelinePlugins& p = *in.plugins;
  const ProblemSetup& ps = *in.ps;
  const LaunchPlan& plan = *in.plan;
  const UpdateBuffers& b = *in.buf;
  const ParamBuffers& pb = *in.par;
  const StageEvents& events = *in.events;
  const int K = ps.K, T = ps.T, nu = ps.nu, S = plan.S, P = pb.P;
  cudaStream_t s = stream_;
  void* vs = static_cast<void*>(s);
  auto stage_ok = [&](const std::string& stage) { return check_.stage(s, validate, stage, error); };
  const std::string pname = p.parameterization->instance_name();
  const DeviceBatch& batch = (*in.batches)[it];
  DeviceBatch theta_batch = batch;  // the sampler draws P steps
  theta_batch.horizon = P;
  const int lane_blocks = (S + kThreads - 1) / kThreads;

  // theta_k = theta + eps_k, the control constants of theta; the costs zeroed.
  p.sampler->cuda()->enqueue_sample(theta_batch, pb.th.get(), vs);
  if (!stage_ok("sample (" + p.sampler->instance_name() + ", theta)")) return false;
  launch_perturb(dim3(lane_blocks, P), kThreads, s, K, S, nu, ps.nominal_rollout, true, false, nullptr,
                 pb.theta.get(), pb.th.get(), nullptr, nullptr, b.ct.get(), b.Ru.get(), b.c0.get(), nullptr, nullptr,
                 0);
  cudaMemsetAsync(b.cost.get(), 0, sizeof(double) * static_cast<std::size_t>(T) * S, s);
  cudaMemsetAsync(b.term.get(), 0, sizeof(double) * static_cast<std::size_t>(S), s);
  if (!stage_ok("perturb (theta)")) return false;
  // v_k = to_controls(theta_k), projected, rolled out.
  pb.cuda->enqueue_to_controls(batch, pb.th.get(), pb.anchor.get(), b.v.get(), vs);
  if (!stage_ok("to_controls (" + pname + ")")) return false;
  events.record(1 + 4 * it, s);
  p.dynamics->cuda()->enqueue_clamp(batch, b.v.get(), vs);
  if (!stage_ok("clamp (" + p.dynamics->instance_name() + ")")) return false;
  p.dynamics->cuda()->enqueue_rollout(batch, b.v.get(), b.x.get(), vs);
  if (!stage_ok("rollout (" + p.dynamics->instance_name() + ")")) return false;
  events.record(2 + 4 * it, s);
  // Side branch: the control terms of theta_k (steps < P, the rest 0), then
  // the parameterisation's own cost of the projected v_k; beside the costs.
  cudaEventRecord(ev_fork_, s);
  cudaStreamWaitEvent(side_, ev_fork_, 0);
  if (P < T)
    cudaMemsetAsync(b.ctl.get() + static_cast<std::size_t>(P) * S, 0,
                    sizeof(double) * static_cast<std::size_t>(T - P) * S, side_);
  const FusedControl fc{b.ct.get(), pb.theta.get(), b.Ru.get(), b.c0.get()};
  launch_control_terms(dim3(lane_blocks, P), kThreads, side_, K, S, nu, fc, pb.th.get(), b.ctl.get());
  pb.cuda->enqueue_control_cost(batch, b.v.get(), pb.anchor.get(), b.ctl.get(), static_cast<void*>(side_));
  cudaEventRecord(ev_join_, side_);
  if (!stage_ok("control terms (theta) and control cost (" + pname + ")") ||
      (validate && !check_(cudaStreamSynchronize(side_), "stage 'control cost'", error)))
    return false;
  for (auto& c : p.costs) {
    c.cost->cuda()->enqueue_cost(batch, b.x.get(), b.v.get(), c.weight, b.cost.get(), b.term.get(), vs);
    if (!stage_ok("cost (" + c.cost->instance_name() + ")")) return false;
  }
  cudaStreamWaitEvent(s, ev_join_, 0);
  launch_totals(true, plan.nred, kThreads, s, K, S, T, b.cost.get(), b.ctl.get(), b.term.get(), b.total.get(),
                b.partials());
  if (!stage_ok("totals")) return false;
  events.record(3 + 4 * it, s);
  const TemperatureArgs ta{ps.adaptive, ps.ess_goal, ps.log_lambda_lo, ps.log_lambda_hi, ps.temperature_steps};
  if (ps.adaptive) {
    launch_temperature(kThreads, s, K, plan.nred, ta, b.total.get(), b.partials(), b.red.get());
    if (!stage_ok("adaptive temperature")) return false;
  }
  launch_weights(plan.nred, kThreads, s, K, plan.nred, ps.lambda, ps.adaptive, it == 0, b.total.get(), b.w.get(),
                 b.partials(), b.red.get(), b.counters.get() + T, in.out->device_diag());
  if (!stage_ok("weights")) return false;
  // theta += sum_k w_k (theta_k - theta) / W, then u = to_controls(theta).
  if (nu <= 4)
    launch_update(4, dim3(P, plan.chunks), plan.update_threads, s, K, S, nu, kUpdateChunk, b.w.get(), pb.th.get(),
                  pb.theta.get(), pb.keep.get(), b.red.get(), b.upart.get(), b.counters.get());
  else
    launch_update(kMaxControlDim, dim3(P, plan.chunks), kThreads, s, K, S, nu, kUpdateChunk, b.w.get(),
                  pb.th.get(), pb.theta.get(), pb.keep.get(), b.red.get(), b.upart.get(), b.counters.get());
  if (!stage_ok("update (theta)")) return false;
  pb.cuda->enqueue_to_controls(in.seq_batch, pb.theta.get(), pb.anchor.get(), b.u.get(), vs);
  if (it == ps.iterations - 1)
    cudaMemcpyAsync(b.keep.get(), b.u.get(), sizeof(float) * static_cast<std::size_t>(T) * nu,
                    cudaMemcpyDeviceToDevice, s);
  if (!stage_ok("to_controls of the nominal (" + pname + ")")) return false;
  events.record(4 + 4 * it, s);
  return true;
}

}  // namespace mppi::cuda_backend
