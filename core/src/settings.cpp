#include "mppi/settings.hpp"

#include <fmt/format.h>

namespace mppi {

void ControllerSettings::declare(ParameterDeclarer& p) {
  p.add("backend", &backend, backend).choices({"cpu", "cuda", "auto"})
      .describe("where the optimizer runs; auto = CUDA when a device is present, else CPU");
  p.add("rollouts", &rollouts, rollouts).range(1, 1 << 24).describe("number of sampled rollouts K");
  p.add("horizon", &horizon, horizon).range(1, 100000).describe("number of prediction steps T");
  p.add("dt", &dt, dt).positive().unit("s").describe("prediction time step");
  p.add("rate", &rate, rate).positive().unit("Hz").describe("control rate");
  p.add("lambda", &lambda, lambda).positive().describe("inverse temperature of the weights");
  p.add("nu", &nu, nu).positive().describe("exploration variance factor");
  p.add("noise_convention", &noise_convention, noise_convention).choices({"paper", "williams"})
      .describe("paper: du ~ N(0, Sigma); williams: du ~ N(0, nu Sigma)");
  p.add("weighting", &weighting, weighting).choices({"total_cost", "cost_to_go"})
      .describe("weights from the total cost, or per step from the cost-to-go");
  p.add("iterations", &iterations, iterations).range(1, 100).describe("optimizer iterations per control step");
  p.add("nominal_rollout", &nominal_rollout, nominal_rollout)
      .describe("rollout 0 uses the unperturbed control sequence");
  p.add("tail_init", &tail_init, tail_init).choices({"zero", "repeat", "nominal"})
      .describe("how the last control is re-initialised after the shift");
  p.add("threads", &threads, threads).range(0, 1024).describe("CPU worker threads, 0 = all cores");
  p.add("seed", &seed, seed).range(0, 9007199254740992.0)
      .describe("base random seed; trial i uses seed + i");
  p.add("state_timeout", &state_timeout, state_timeout).positive().unit("s")
      .describe("no fresh state for this long engages the failsafe");
  p.add("failsafe", &failsafe, failsafe).choices({"hover", "land", "stop"})
      .describe("failsafe action: hold the nominal input, descend, or stop publishing");
  p.add("control_cost_scale", &control_cost_scale, control_cost_scale).at_least(0.0)
      .describe("factor on the control terms (1 = the paper's 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du, "
                "0 = weights from the state costs only)");
  p.add("visualize_rollouts", &visualize_rollouts, visualize_rollouts).range(0, 1 << 24)
      .describe("record this many sampled rollouts (evenly spaced over K) for visualisation "
                "(transport rollout markers); 0 = off, at most rollouts");
  p.add("cuda_fusion", &cuda_fusion, cuda_fusion).choices({"auto", "on", "off"})
      .describe("backend cuda: fused kernels offered by the plugins (perturbed sampling; rollout and cost in "
                "one kernel, no stored states); auto = for K >= 16384, where they pay");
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
  if (visualize_rollouts < 0 || visualize_rollouts > rollouts) {
    if (error)
      *error = fmt::format("visualize_rollouts ({}) must be between 0 and rollouts ({})", visualize_rollouts,
                           rollouts);
    return false;
  }
  return true;
}

}  // namespace mppi
