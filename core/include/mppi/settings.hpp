// mppi/settings.hpp - the controller's own settings (YAML `controller:`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/parameters.hpp"

namespace mppi {

struct ControllerSettings {
  std::string backend = "cpu";        ///< cpu | cuda | auto
  int rollouts = 2700;                ///< K
  int horizon = 150;                  ///< T
  double dt = 0.02;                   ///< prediction step [s]
  double rate = 50.0;                 ///< control rate [Hz]
  double lambda = 0.02;               ///< inverse temperature
  double nu = 1000.0;                 ///< exploration variance factor
  /// paper: du ~ N(0, Sigma), nu only in the cost term;
  /// williams: du ~ N(0, nu Sigma) (Williams et al. 2017).
  std::string noise_convention = "paper";
  /// total_cost: weights from the total cost S_k (most codes);
  /// cost_to_go: step t weighted by the cost from t onward (the paper's update equation).
  std::string weighting = "total_cost";
  int iterations = 1;                 ///< optimizer iterations per control step
  bool nominal_rollout = true;        ///< rollout 0 uses the unperturbed sequence
  std::string tail_init = "nominal";  ///< zero | repeat | nominal (the dynamics' nominal input)
  int threads = 0;                    ///< CPU threads, 0 = all cores
  std::int64_t seed = 1;              ///< base seed (a trial adds its index)
  /// Failsafe when no fresh state arrives for state_timeout seconds:
  /// hover (nominal input), land, or stop (publish nothing).
  double state_timeout = 0.5;
  std::string failsafe = "hover";
  /// Factor on the control terms 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du (R = lambda Sigma^-1).
  /// 1 = the paper. Their spread over rollouts does not scale with lambda (in the exponent it is
  /// u'Sigma^-1 du etc.), so with a large nominal input (hover thrust) it can decide the weights
  /// alone; 0 drops them (weights from the state costs only).
  double control_cost_scale = 1.0;
  /// Record the states of this many sampled rollouts (evenly spaced over K,
  /// fixed at create()) for visualisation; 0 = off. See Optimizer::rollout_states().
  int visualize_rollouts = 0;
  /// CUDA backend: use the fused kernels plugins offer (a sampler writing the
  /// perturbed controls, a dynamics/cost pair rolling out and costing in one
  /// kernel, without storing the states). auto = where it pays (K >= 16384),
  /// on, off. The results are the same either way (to rounding).
  std::string cuda_fusion = "auto";

  /// Declares every field with its default, range, unit and description
  /// (the same machinery plugins use; `mppi_plugins describe controller`).
  void declare(ParameterDeclarer& p);
  /// Cross-field checks (e.g. rate vs dt); one line on failure.
  bool IsValid(std::string* error) const;
};

}  // namespace mppi
