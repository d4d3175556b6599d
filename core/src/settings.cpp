#include "mppi/settings.hpp"

#include <cmath>

#include <fmt/format.h>

namespace mppi {

template <>
const std::vector<EnumChoice<BackendChoice>>& setting_choices<BackendChoice>() {
  static const std::vector<EnumChoice<BackendChoice>> c = {
      {"cpu", BackendChoice::kCpu}, {"cuda", BackendChoice::kCuda}, {"auto", BackendChoice::kAuto}};
  return c;
}
template <>
const std::vector<EnumChoice<NoiseConvention>>& setting_choices<NoiseConvention>() {
  static const std::vector<EnumChoice<NoiseConvention>> c = {{"paper", NoiseConvention::kPaper},
                                                             {"williams", NoiseConvention::kWilliams}};
  return c;
}
template <>
const std::vector<EnumChoice<Weighting>>& setting_choices<Weighting>() {
  static const std::vector<EnumChoice<Weighting>> c = {{"total_cost", Weighting::kTotalCost},
                                                       {"cost_to_go", Weighting::kCostToGo}};
  return c;
}
template <>
const std::vector<EnumChoice<TailInit>>& setting_choices<TailInit>() {
  static const std::vector<EnumChoice<TailInit>> c = {
      {"zero", TailInit::kZero}, {"repeat", TailInit::kRepeat}, {"nominal", TailInit::kNominal}};
  return c;
}
template <>
const std::vector<EnumChoice<CudaFusion>>& setting_choices<CudaFusion>() {
  static const std::vector<EnumChoice<CudaFusion>> c = {
      {"auto", CudaFusion::kAuto}, {"on", CudaFusion::kOn}, {"off", CudaFusion::kOff}};
  return c;
}

template <>
const std::vector<EnumChoice<Temperature>>& setting_choices<Temperature>() {
  static const std::vector<EnumChoice<Temperature>> c = {{"fixed", Temperature::kFixed},
                                                         {"adaptive", Temperature::kAdaptive}};
  return c;
}

void ControllerSettings::declare(ParameterDeclarer& p) {
  p.add_enum("backend", &backend, backend, setting_choices<BackendChoice>())
      .describe("where the optimizer runs; auto = CUDA when a device is present, else CPU");
  p.add("rollouts", &rollouts, rollouts).range(1, 1 << 24).describe("number of sampled rollouts K");
  p.add("horizon", &horizon, horizon).range(1, 100000).describe("number of prediction steps T");
  p.add("dt", &dt, dt).range(kMinDt, kMaxDt).unit("s")
      .describe(fmt::format("prediction time step; horizon * dt at most {:g} s, the control period 1 / rate "
                            "between {:g} and {:g} steps dt", kMaxHorizonSeconds, kMinStepsPerCycle,
                            kMaxStepsPerCycle));
  p.add("rate", &rate, rate).range(kMinRate, kMaxRate).unit("Hz").describe("control rate");
  p.add("lambda", &lambda, lambda).positive().describe("inverse temperature of the weights");
  p.add_enum("temperature", &temperature, temperature, setting_choices<Temperature>())
      .describe("fixed: the weights use lambda; adaptive: each update chooses the temperature of the weights "
                "(bisection on log lambda over the rollout costs) so that the effective sample size reaches "
                "ess_target x rollouts, within lambda_min..lambda_max; R = lambda Sigma^-1 keeps lambda");
  p.add("ess_target", &ess_target, ess_target).range(0.0, 1.0).greater_than(0.0)
      .describe("temperature adaptive: effective sample size sought, as a fraction of rollouts, in (0, 1]");
  p.add("lambda_min", &lambda_min, lambda_min).positive()
      .describe("temperature adaptive: smallest temperature chosen (units of the rollout costs)");
  p.add("lambda_max", &lambda_max, lambda_max).positive()
      .describe("temperature adaptive: largest temperature chosen (units of the rollout costs), > lambda_min");
  p.add("nu", &nu, nu).positive().describe("exploration variance factor");
  p.add_enum("noise_convention", &noise_convention, noise_convention, setting_choices<NoiseConvention>())
      .describe("paper: du ~ N(0, Sigma); williams: du ~ N(0, nu Sigma)");
  p.add_enum("weighting", &weighting, weighting, setting_choices<Weighting>())
      .describe("weights from the total cost, or per step from the cost-to-go");
  p.add("iterations", &iterations, iterations).range(1, 100).describe("optimizer iterations per control step");
  p.add("nominal_rollout", &nominal_rollout, nominal_rollout)
      .describe("rollout 0 uses the unperturbed control sequence");
  p.add_enum("tail_init", &tail_init, tail_init, setting_choices<TailInit>())
      .describe("how the last control is re-initialised after the shift");
  p.add("threads", &threads, threads).range(0, 1024).describe("CPU worker threads, 0 = all cores");
  p.add("seed", &seed, seed).range(0, 9007199254740992.0)
      .describe("base random seed; trial i uses seed + i");
  p.add("state_timeout", &state_timeout, state_timeout).positive().unit("s")
      .describe("no fresh state for this long engages the failsafe");
  p.add("failsafe", &failsafe, failsafe)
      .describe("failsafe command: nominal (the dynamics' nominal input), stop (publish nothing), or a mode the "
                "dynamics plugin offers (Dynamics::failsafe_modes()); checked "
                "when the pipeline is built");
  p.add("control_cost_scale", &control_cost_scale, control_cost_scale).at_least(0.0)
      .describe("factor on the control terms (1 = the paper's 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du, "
                "0 = weights from the state costs only)");
  p.add("visualize_rollouts", &visualize_rollouts, visualize_rollouts).range(0, 1 << 24)
      .describe("record this many sampled rollouts (evenly spaced over K) for visualisation "
                "(transport rollout markers); 0 = off, at most rollouts");
  p.add_enum("cuda_fusion", &cuda_fusion, cuda_fusion, setting_choices<CudaFusion>())
      .describe(fmt::format("backend cuda: fused kernels offered by the plugins (perturbed sampling; rollout and "
                            "cost in one kernel, no stored states); auto = for K >= {}, where they pay",
                            kCudaFusionMinRollouts));
  p.add("cuda_graph", &cuda_graph, cuda_graph)
      .describe("backend cuda: replay each iteration as one captured CUDA graph; false enqueues the same work "
                "every iteration (debugging; the same numbers bit for bit)");
  p.add("cuda_presample", &cuda_presample, cuda_presample)
      .describe("backend cuda: with a counter-based sampler and separate kernels, draw the next iteration's "
                "first noise on a side branch of this one; false draws it in the chain (the same numbers)");
  p.add("cuda_fuse_costs", &cuda_fuse_costs, cuda_fuse_costs)
      .describe("backend cuda: where the dynamics offers it for every cost of the pipeline, project, roll out "
                "and evaluate all the costs in one kernel; false launches each part's kernel (the same numbers "
                "bit for bit)");
  p.add("cuda_fuse_costs_max_rollouts", &cuda_fuse_costs_max_rollouts, cuda_fuse_costs_max_rollouts)
      .range(0, 1 << 24)
      .describe("backend cuda: cuda_fuse_costs applies up to this many rollouts; above, the separate kernels "
                "run (the faster ones at large K)");
  p.add("cuda_stage_events", &cuda_stage_events, cuda_stage_events)
      .describe("backend cuda: record CUDA events between the stages inside the graph for per-stage times "
                "(each event adds about a microsecond to the iteration)");
  p.add("reference_path_capacity", &reference_path_capacity, reference_path_capacity).range(0, 1 << 20)
      .describe("backend cuda: poses of the reference path kept on the device (x, y, z, yaw); a longer path "
                "keeps its first poses (counted in the optimizer's diagnostics)");
}

bool ControllerSettings::IsValid(std::string* error) const {
  if (rollouts < 1 || horizon < 1) {
    if (error) *error = fmt::format("rollouts ({}) and horizon ({}) must be at least 1", rollouts, horizon);
    return false;
  }
  if (!(dt > 0) || !(lambda > 0) || !(nu > 0) || !(rate > 0)) {
    if (error) *error = "dt, lambda, nu and rate must be positive";
    return false;
  }
  if (!(ess_target > 0.0 && ess_target <= 1.0)) {
    if (error)
      *error = fmt::format("ess_target {} is outside (0, 1]: it is a fraction of the rollouts (e.g. 0.01)",
                           ess_target);
    return false;
  }
  if (!(lambda_min > 0.0) || !(lambda_max > lambda_min) || !std::isfinite(lambda_max)) {
    if (error)
      *error = fmt::format("lambda_min {} and lambda_max {} must satisfy 0 < lambda_min < lambda_max < inf "
                           "(the bounds of the adaptive temperature)", lambda_min, lambda_max);
    return false;
  }
  if (!(dt >= kMinDt && dt <= kMaxDt)) {
    if (error) *error = fmt::format("dt {} s is out of range [{:g}, {:g}] s", dt, kMinDt, kMaxDt);
    return false;
  }
  if (!(rate >= kMinRate && rate <= kMaxRate)) {
    if (error) *error = fmt::format("rate {} Hz is out of range [{:g}, {:g}] Hz", rate, kMinRate, kMaxRate);
    return false;
  }
  if (const double seconds = horizon * dt; seconds > kMaxHorizonSeconds) {
    if (error)
      *error = fmt::format("horizon {} x dt {} s = {:g} s of prediction, more than {:g} s; lower horizon or dt",
                           horizon, dt, seconds, kMaxHorizonSeconds);
    return false;
  }
  if (const double steps = 1.0 / (rate * dt); !(steps >= kMinStepsPerCycle && steps <= kMaxStepsPerCycle)) {
    if (error)
      *error = fmt::format("the control period 1 / rate = {:g} s is {:g} prediction steps of dt {} s, outside "
                           "[{:g}, {:g}]; use a rate near 1 / dt = {:g} Hz",
                           1.0 / rate, steps, dt, kMinStepsPerCycle, kMaxStepsPerCycle, 1.0 / dt);
    return false;
  }
  if (visualize_rollouts < 0 || visualize_rollouts > rollouts) {
    if (error)
      *error = fmt::format("visualize_rollouts ({}) must be between 0 and rollouts ({})", visualize_rollouts,
                           rollouts);
    return false;
  }
  return true;
}

}  // namespace mppi
