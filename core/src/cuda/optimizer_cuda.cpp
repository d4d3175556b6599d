// optimizer_cuda.cpp - the CUDA backend of the MPPI update: the Optimizer
// interface over its collaborators (host code; the kernels are in kernels/):
//   LaunchPlan       how an iteration runs for this problem (grids, paths)
//   UpdateBuffers    the device buffers of the update
//   RefreshBlock     per-replay values in (IterationBlocks, the parts' slices)
//   OutputBlock      diagnostics and the nominal sequence out
//   IterationGraph   the work of one iteration, captured into a CUDA graph
//   DeviceMapCopy    the controller's map on the device
//   DevicePath       Reference::path on the device
//   StageEvents      per-stage times (controller.cuda_stage_events)
//   NominalSequence  the host mirror of the nominal sequence (shared with the CPU backend)
// The arithmetic mirrors optimizer_cpu.cpp operation by operation (control
// terms in float without FMA contraction, costs and sums in double, the sum
// over t backwards from the terminal cost); reductions over rollouts are
// fixed-order trees (no atomics), so results do not depend on scheduling and
// agree with the CPU backend to rounding.
#include <cuda_runtime.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "cuda/cuda_check.hpp"
#include "cuda/iteration_blocks.hpp"
#include "cuda/iteration_graph.hpp"
#include "cuda/kernels/launch.hpp"
#include "cuda/launch_plan.hpp"
#include "cuda/map_upload.hpp"
#include "cuda/param_path.hpp"
#include "cuda/reference_path.hpp"
#include "cuda/stage_events.hpp"
#include "cuda/update_buffers.hpp"
#include "mppi/optimizer.hpp"
#include "nominal_sequence.hpp"
#include "optimizer_internal.hpp"

namespace mppi {
namespace {

using namespace cuda_backend;
using Clock = std::chrono::steady_clock;

class CudaOptimizer final : public Optimizer {
 public:
  CudaOptimizer(const PipelinePlugins& p, const ProblemSetup& ps, Logger* logger)
      : p_(p), ps_(ps), logger_(logger), seq_(ps.T, ps.nu, ps.tail, ps.nominal_u, ps.history_length) {}

  ~CudaOptimizer() override {
    // The graph first (it holds kernels of plugin libraries), then the memory
    // (members), then the streams; the plugins (and their libraries) last.
    graph_.destroy_graph();
    graph_.synchronize();
  }

  /// Allocates, prepares the plugins, validates one ungraphed pass, captures the graph.
  bool init(std::string* error) {
    const int K = ps_.K, T = ps_.T, nx = ps_.nx, nu = ps_.nu, I = ps_.iterations;
    check_ = CudaCheck(fmt::format("K={} (stride {}), T={}, nx={}, nu={}", K, ps_.Kp, T, nx, nu));
    const std::string& sizes = check_.sizes();
    if (ps_.cost_to_go) {
      *error = "backend 'cuda': controller.weighting 'cost_to_go' is not implemented on the GPU; use "
               "weighting: total_cost or backend: cpu";
      return false;
    }
    int ndev = 0;
    cudaError_t e = cudaGetDeviceCount(&ndev);
    cudaGetLastError();  // start from a clean (non-sticky) error state
    if (e != cudaSuccess || ndev == 0) {
      *error = fmt::format("backend 'cuda': no CUDA device: {}",
                           e != cudaSuccess ? cuda_msg(e) : std::string("no device found"));
      return false;
    }
    if (!graph_.create(check_, error)) return false;
    plan_ = LaunchPlan::for_problem(ps_);
    if (ps_.parameterized) plan_.staged = false;  // the theta path's control terms have their own kernel
    // The device halves, checked before anything is allocated.
    struct Named { CudaPart* part; std::string name; };
    std::vector<Named> parts;
    parts.push_back({p_.dynamics->cuda(), p_.dynamics->instance_name()});
    parts.push_back({p_.sampler->cuda(), p_.sampler->instance_name()});
    if (p_.smoother) parts.push_back({p_.smoother->cuda(), p_.smoother->instance_name()});
    for (auto& c : p_.costs) parts.push_back({c.cost->cuda(), c.cost->instance_name()});
    if (ps_.parameterized) parts.push_back({p_.parameterization->cuda(), p_.parameterization->instance_name()});
    for (auto& n : parts) {
      if (!n.part) {
        *error = fmt::format("backend 'cuda': plugin instance '{}' has no CUDA implementation", n.name);
        return false;
      }
      parts_.push_back(n.part);
    }
    if (!refresh_.create(I, parts_, sizes, error) || !buf_.allocate(ps_, plan_, sizes, error) ||
        !out_.create(T, nu, check_, error) || !buf_.allocate_recorded(ps_, plan_, check_, error) ||
        !map_.create(p_.map, check_, error) || !path_.create(ps_.path_capacity, sizes, error) ||
        !buf_.upload_constants(ps_, check_, error))
      return false;

    weights_out_.assign(K, 0.0);
    costs_out_.assign(K, 0.0);
    nom_states_.assign(static_cast<std::size_t>(T + 1) * nx, 0.f);
    nom_x_.assign(static_cast<std::size_t>(T + 1) * nx * kBlockLanes, 0.f);
    nom_v_.assign(static_cast<std::size_t>(T) * nu * kBlockLanes, 0.f);
    std::fill(std::begin(x0_), std::end(x0_), 0.f);

    // Batches, one per inner iteration (they differ by the IterationBlock).
    batches_.resize(I);
    for (int it = 0; it < I; ++it) {
      DeviceBatch& b = batches_[it];
      b.rollouts = K;
      b.stride = plan_.S;
      b.horizon = T;
      b.dt = ps_.dt;
      b.nx = nx;
      b.nu = nu;
      b.iter = refresh_.device_iterations() + it;
      map_.describe(&b.map);
      b.path = path_.device();
      b.path_capacity = path_.capacity();
    }
    in_.plugins = &p_;
    in_.ps = &ps_;
    in_.plan = &plan_;
    in_.buf = &buf_;
    in_.refresh = &refresh_;
    in_.out = &out_;
    in_.events = &events_;
    in_.batches = &batches_;
    in_.seq_batch = batches_[0];
    in_.seq_batch.rollouts = 1;
    in_.seq_batch.stride = 1;
    in_.next_batch = batches_[0];
    in_.next_batch.iter = refresh_.device_iterations() + I;

    p_.sampler->set_scale(ps_.williams ? ps_.nu_factor : 1.0);
    // Prepare every device half (allocations happen here, outside capture).
    refresh_.bind();
    for (auto& n : parts) {
      std::string why;
      if (!n.part->prepare(batches_[0], &why)) {
        *error = fmt::format("backend 'cuda': {}: preparing the device half failed ({}): {}", n.name, sizes, why);
        return false;
      }
    }
    // Fused kernels (controller.cuda_fusion): a sampler that writes the
    // perturbed controls itself; a dynamics that evaluates the (single) cost
    // in its rollout, so that the states need not be stored.
    in_.fctl = buf_.fused_control();
    if (ps_.cuda_fusion && ps_.parameterized && logger_)
      logger_->info(fmt::format("cuda optimizer: fused kernels off: parameterization '{}' samples theta, not u",
                                p_.parameterization->instance_name()));
    if (ps_.cuda_fusion && !ps_.parameterized) {
      plan_.fused_sample = p_.sampler->cuda()->can_sample_perturbed();
      if (p_.costs.size() == 1) {
        in_.fcost = p_.costs[0].cost->cuda()->fused();
        plan_.fused_rollout = in_.fcost.key != nullptr && p_.dynamics->cuda()->can_fuse(in_.fcost);
      }
      if (logger_)
        logger_->info(fmt::format(
            "cuda optimizer: fused kernels: perturbed sampling {} ({}), rollout with cost {} ({} + {})",
            plan_.fused_sample ? "on" : "off", p_.sampler->instance_name(), plan_.fused_rollout ? "on" : "off",
            p_.dynamics->instance_name(),
            p_.costs.size() == 1 ? p_.costs[0].cost->instance_name() : std::string("several costs")));
    }
    // Every cost in the dynamics' rollout kernel (controller.cuda_fuse_costs),
    // where the single-cost fused rollout is not in use and the dynamics
    // knows every cost's device function. (Not with a parameterisation: its
    // theta path runs the separate kernels, cuda/param_path.hpp.)
    if (ps_.cuda_fuse_costs && !ps_.parameterized && !plan_.fused_rollout && !p_.costs.empty() &&
        p_.costs.size() <= static_cast<std::size_t>(kMaxFusedCosts)) {
      in_.fcosts = FusedCostList{};
      bool all = true;
      for (auto& c : p_.costs) {
        const FusedCost f = c.cost->cuda()->fused();
        all = all && f.key != nullptr;
        in_.fcosts.cost[in_.fcosts.count] = f;
        in_.fcosts.weight[in_.fcosts.count] = c.weight;
        ++in_.fcosts.count;
      }
      plan_.fused_costs = all && p_.dynamics->cuda()->can_fuse_costs(in_.fcosts);
      if (logger_)
        logger_->info(fmt::format("cuda optimizer: rollout with every cost in one kernel {} ({}, {} costs)",
                                  plan_.fused_costs ? "on" : "off", p_.dynamics->instance_name(),
                                  p_.costs.size()));
    }
    // Noise drawn ahead: a counter-based sampler's next draws on a side branch
    // of this replay (the separate-kernel path; the fused sampler has no noise
    // buffer). controller.cuda_presample false: draw in the chain.
    plan_.presample =
        !plan_.fused_sample && !ps_.parameterized && p_.sampler->cuda()->counter_based() && ps_.cuda_presample;
    if (!buf_.allocate_planned(ps_, plan_, sizes, error)) return false;
    if (ps_.parameterized) {
      par_.cuda = p_.parameterization->cuda();
      if (!par_.allocate(ps_, plan_, sizes, error)) return false;
      theta_host_.assign(static_cast<std::size_t>(par_.P) * nu, 0.f);
      in_.par = &par_;
    }
    // The refresh block read by the first kernel (mapped memory) when no
    // kernel before it reads the block: the sampler comes after it.
    plan_.refresh_in_kernel = refresh_.mapped() != nullptr && (plan_.presample || plan_.fused_sample);
    if (plan_.staged && plan_.staged_shmem > 48 * 1024 &&
        !check_(allow_staged_totals_shared_memory(plan_.staged_shmem), "sizing the totals' shared memory", error))
      return false;
    if (ps_.cuda_stage_events && !events_.create(I, check_, error)) return false;
    reset(nullptr);
    // One ungraphed pass with a check after every stage: a kernel error is
    // reported with the stage that raised it.
    for (auto* part : parts_) part->before_replay(graph_.stream());
    if (plan_.presample) graph_.enqueue_noise_first(in_);
    if (!graph_.enqueue(in_, true, error)) return false;
    if (!check_(cudaStreamSynchronize(graph_.stream()), "first (ungraphed) iteration", error)) return false;
    if (!graph_.capture(in_, error)) return false;
    reset(nullptr);
    diag_ = OptimizerDiagnostics{};
    noise_ahead_valid_ = false;  // the first replay draws its own noise first
    return check_(cudaStreamSynchronize(graph_.stream()), "preparing the first replay", error);
  }

  Backend backend() const override { return Backend::kCuda; }
  int rollouts() const override { return ps_.K; }
  int horizon() const override { return ps_.T; }
  int nx() const override { return ps_.nx; }
  int nu() const override { return ps_.nu; }

  void reset(const float* u_init) override {
    const std::size_t bytes = sizeof(float) * ps_.T * ps_.nu;
    seq_.reset(u_init);
    cudaStream_t s = graph_.stream();
    if (in_.par) {
      // As the CPU backend: theta fitted to the sequence relative to its u_0
      // (on the host), u as theta gives it; both and the anchor go up.
      const int nu = ps_.nu;
      float* u = seq_.controls();
      float anchor[kMaxControlDim];
      std::memcpy(anchor, u, sizeof(float) * nu);
      p_.parameterization->from_controls(u, anchor, theta_host_.data());
      p_.parameterization->to_controls(BatchView<const float>{theta_host_.data(), par_.P, nu, 1, 1}, anchor,
                                       BatchView<float>{u, ps_.T, nu, 1, 1});
      cudaMemcpyAsync(par_.theta.get(), theta_host_.data(), sizeof(float) * theta_host_.size(),
                      cudaMemcpyHostToDevice, s);
      cudaMemcpyAsync(par_.anchor.get(), anchor, sizeof(float) * nu, cudaMemcpyHostToDevice, s);
      cudaStreamSynchronize(s);  // `anchor` is on this stack
    }
    std::memcpy(out_.host_u(), seq_.controls(), bytes);
    const int zero = 0;
    cudaMemcpyAsync(buf_.u.get(), seq_.controls(), bytes, cudaMemcpyHostToDevice, s);
    cudaMemcpyAsync(out_.device_u(), seq_.controls(), bytes, cudaMemcpyHostToDevice, s);
    cudaMemcpyAsync(buf_.hist_len.get(), &zero, sizeof(int), cudaMemcpyHostToDevice, s);
    cudaStreamSynchronize(s);
  }

  void set_reference(const Reference& ref) override {
    p_.dynamics->set_reference(ref);  // its clamp kernel reads the device copy (iter->reference)
    for (auto& c : p_.costs) c.cost->set_reference(ref);
    ref_ = make_device_reference(ref);
    ref_.path_size = path_.stage(ref);  // uploaded before the next replay
    diag_.path_truncated = path_.truncated();
  }

  // The changed cells go up now, on the stream, ahead of the next replay.
  void map_changed() override {
    if (map_.upload_changes(graph_.stream())) return;
    if (!failed_ && logger_)
      logger_->error("cuda optimizer: the map's geometry changed after creation; the device copy keeps the "
                     "old grid (recreate the optimizer)");
    failed_ = true;
  }

  const float* iterate(const float* x0) override {
    const auto t0 = Clock::now();
    const int nx = ps_.nx;
    cudaStream_t s = graph_.stream();
    std::memcpy(x0_, x0, sizeof(float) * nx);
    refresh_.write_iterations(diag_.iteration, ps_.seed, x0, nx, ref_);
    path_.upload(s);
    refresh_.bind();
    for (auto* part : parts_) part->before_replay(s);
    // Noise drawn ahead for another counter (first replay, after a failure):
    // draw this update's first.
    if (plan_.presample && (!noise_ahead_valid_ || noise_ahead_for_ != diag_.iteration))
      graph_.enqueue_noise_first(in_);
    cudaError_t e = cudaSuccess;
    if (!ps_.cuda_graph) {
      std::string why;
      if (!graph_.enqueue(in_, false, &why))
        e = cudaGetLastError() != cudaSuccess ? cudaErrorLaunchFailure : cudaErrorUnknown;
    } else {
      e = graph_.launch();
    }
    if (e == cudaSuccess) e = cudaStreamSynchronize(s);
    if (e != cudaSuccess) {
      // Hold the previous command; report once (error path, not the normal hot path).
      if (!failed_ && logger_)
        logger_->error(fmt::format("cuda optimizer: iteration failed ({}): {}", check_.sizes(), cuda_msg(e)));
      failed_ = true;
      diag_.all_rejected = true;
      noise_ahead_valid_ = false;
      return seq_.command();
    }
    const DeviceDiag& d = out_.host_diag();
    diag_.effective_sample_size = d.ess;
    diag_.lambda = d.lambda;
    diag_.min_cost = d.min_cost;
    diag_.mean_cost = d.mean_cost;
    diag_.rejected = d.rejected;
    diag_.rejected_total += static_cast<std::uint64_t>(d.rejected_sum);
    diag_.all_rejected = d.all_rejected != 0;
    diag_.iteration += static_cast<std::uint64_t>(ps_.iterations);
    noise_ahead_for_ = diag_.iteration;  // the side branch drew the next update's noise
    noise_ahead_valid_ = plan_.presample;
    std::memcpy(seq_.controls(), out_.host_u(), sizeof(float) * ps_.T * ps_.nu);
    seq_.publish();
    if (events_.enabled()) events_.read(&times_);
    times_.total = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return seq_.command();
  }

  void shift() override {
    // Device: the executed u_0 is the head of the output block's copy of u
    // (the command of the last replay or reset); not waited for.
    // With a parameterisation: tail and anchor first (from u_{T-1} and the
    // command, before u moves), theta shifted and mapped after.
    if (in_.par)
      launch_param_tail(graph_.stream(), ps_.T, ps_.nu, static_cast<int>(ps_.tail), buf_.nominal.get(), buf_.u.get(),
                        out_.device_u(), par_.tail.get(), par_.anchor.get());
    launch_shift(kThreads, graph_.stream(), ps_.T, ps_.nu, ps_.history_length, static_cast<int>(ps_.tail),
                 buf_.nominal.get(), out_.device_u(), buf_.u.get(), buf_.hist.get(), buf_.hist_len.get());
    if (in_.par) {
      void* s = static_cast<void*>(graph_.stream());
      par_.cuda->enqueue_shift(par_.theta.get(), par_.tail.get(), s);
      par_.cuda->enqueue_to_controls(in_.seq_batch, par_.theta.get(), par_.anchor.get(), buf_.u.get(), s);
    }
    // The host mirror, by the same rules (with a parameterisation the
    // device's u is theta's map; the next iterate() brings it back).
    seq_.shift();
  }

  const float* nominal_controls() const override { return seq_.controls(); }

  const float* nominal_states() override {
    // On the host through the plugin's CPU step, 32 identical lanes (the CPU
    // backend's block), lane 0 kept. Not hot path.
    constexpr int L = kBlockLanes;
    const int T = ps_.T, nu = ps_.nu, nx = ps_.nx;
    const float* u = seq_.controls();
    for (int t = 0; t < T; ++t)
      for (int j = 0; j < nu; ++j)
        for (int l = 0; l < L; ++l)
          nom_v_[(static_cast<std::size_t>(t) * nu + j) * L + l] = u[static_cast<std::size_t>(t) * nu + j];
    for (int i = 0; i < nx; ++i)
      for (int l = 0; l < L; ++l) nom_x_[static_cast<std::size_t>(i) * L + l] = x0_[i];
    for (int t = 0; t < T; ++t) {
      BatchView<const float> xv{nom_x_.data() + static_cast<std::size_t>(t) * nx * L, 1, nx, L, L};
      BatchView<const float> uv{nom_v_.data() + static_cast<std::size_t>(t) * nu * L, 1, nu, L, L};
      BatchView<float> xn{nom_x_.data() + static_cast<std::size_t>(t + 1) * nx * L, 1, nx, L, L};
      p_.dynamics->step(xv, uv, ps_.dt, xn);
    }
    for (int t = 0; t <= T; ++t)
      for (int i = 0; i < nx; ++i)
        nom_states_[static_cast<std::size_t>(t) * nx + i] = nom_x_[(static_cast<std::size_t>(t) * nx + i) * L];
    return nom_states_.data();
  }

  const std::vector<double>& weights() override {
    cudaMemcpy(weights_out_.data(), buf_.w.get(), sizeof(double) * ps_.K, cudaMemcpyDeviceToHost);
    double z = 0.0;
    for (double w : weights_out_) z += w;
    if (z > 0)
      for (double& w : weights_out_) w /= z;
    return weights_out_;
  }
  const std::vector<double>& costs() override {
    cudaMemcpy(costs_out_.data(), buf_.total.get(), sizeof(double) * ps_.K, cudaMemcpyDeviceToHost);
    return costs_out_;
  }
  const OptimizerDiagnostics& diagnostics() const override { return diag_; }
  const StageTimes& last_times() const override { return times_; }

  // Requested diagnostics: one asynchronous copy of the gathered states into
  // pinned memory, then a wait on the stream (only when asked).
  const float* rollout_states(int* count) override {
    if (count) *count = 0;
    if (plan_.vis_n == 0) return nullptr;
    cudaStream_t s = graph_.stream();
    cudaError_t e = cudaMemcpyAsync(buf_.h_vis.get(), buf_.vis.get(), buf_.vis.bytes(), cudaMemcpyDeviceToHost, s);
    if (e == cudaSuccess) e = cudaStreamSynchronize(s);
    if (e != cudaSuccess) {
      cudaGetLastError();
      return nullptr;
    }
    if (count) *count = plan_.vis_n;
    return buf_.h_vis.get();
  }

 private:
  PipelinePlugins p_;
  ProblemSetup ps_;
  Logger* logger_ = nullptr;
  CudaCheck check_;
  LaunchPlan plan_;
  IterationGraph graph_;          // the streams outlive every buffer below
  RefreshBlock refresh_;
  OutputBlock out_;
  UpdateBuffers buf_;
  DeviceMapCopy map_;
  DevicePath path_;
  StageEvents events_;
  std::vector<CudaPart*> parts_;  // dynamics, sampler, smoother, costs, parameterization: the refresh block's order
  ParamBuffers par_;              // the theta path (a parameterisation other than direct)
  std::vector<float> theta_host_; // reset()'s theta (P x nu)
  std::vector<DeviceBatch> batches_;
  IterationInputs in_;
  NominalSequence seq_;           // host mirror of the device sequence; the command
  bool noise_ahead_valid_ = false;      // buf_.eps holds the noise of iteration noise_ahead_for_
  std::uint64_t noise_ahead_for_ = 0;
  DeviceReference ref_{};
  bool failed_ = false;
  std::vector<float> nom_x_, nom_v_, nom_states_;
  std::vector<double> weights_out_, costs_out_;
  float x0_[kMaxStateDim];
  OptimizerDiagnostics diag_;
  StageTimes times_;
};

}  // namespace

std::unique_ptr<Optimizer> create_cuda_optimizer(const ControllerSettings& settings,
                                                 const PipelinePlugins& plugins, std::string* error,
                                                 Logger* logger) {
  std::string why;
  ProblemSetup setup;
  if (!prepare_problem(settings, plugins, &setup, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  auto opt = std::make_unique<CudaOptimizer>(plugins, setup, logger);
  if (!opt->init(&why)) {
    if (error) *error = why;
    return nullptr;
  }
  return opt;
}

}  // namespace mppi
