// mppi/settings.hpp - the controller's own settings (YAML `controller:`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mppi/parameters.hpp"

namespace mppi {

/// controller.backend: where the optimizer runs.
enum class BackendChoice { kCpu, kCuda, kAuto };
/// controller.noise_convention. kPaper: du ~ N(0, Sigma), nu only in the cost
/// term; kWilliams: du ~ N(0, nu Sigma) (Williams et al. 2017).
enum class NoiseConvention { kPaper, kWilliams };
/// controller.weighting. kTotalCost: weights from the total cost S_k (most
/// codes); kCostToGo: step t weighted by the cost from t onward (the paper's
/// update equation).
enum class Weighting { kTotalCost, kCostToGo };
/// controller.tail_init: the last control after a shift (kNominal: the
/// dynamics' nominal input; kRepeat: the previous last control stays).
enum class TailInit { kZero, kRepeat, kNominal };
/// controller.cuda_fusion: the fused kernels plugins offer (kAuto: from
/// kCudaFusionMinRollouts rollouts on).
enum class CudaFusion { kAuto, kOn, kOff };
/// controller.temperature. kFixed: the weights use controller.lambda; kAdaptive:
/// every update chooses the temperature of the weights so that the effective
/// sample size reaches controller.ess_target x K (within lambda_min..lambda_max).
enum class Temperature { kFixed, kAdaptive };

/// controller.cuda_fusion auto: the fused kernels from this many rollouts on
/// (below, the states fit in L2 and the separate kernels are as fast).
inline constexpr int kCudaFusionMinRollouts = 16384;

/// The YAML spellings of an enum-valued setting, in declaration order
/// (specialised for the six enums above).
template <class E>
const std::vector<EnumChoice<E>>& setting_choices();
template <>
const std::vector<EnumChoice<BackendChoice>>& setting_choices<BackendChoice>();
template <>
const std::vector<EnumChoice<NoiseConvention>>& setting_choices<NoiseConvention>();
template <>
const std::vector<EnumChoice<Weighting>>& setting_choices<Weighting>();
template <>
const std::vector<EnumChoice<TailInit>>& setting_choices<TailInit>();
template <>
const std::vector<EnumChoice<CudaFusion>>& setting_choices<CudaFusion>();
template <>
const std::vector<EnumChoice<Temperature>>& setting_choices<Temperature>();

/// The YAML spelling of a setting's value ("cuda", "cost_to_go", ...), or
/// null for a value outside its enum.
template <class E>
const char* setting_name(E v) {
  return enum_name(setting_choices<E>(), v);
}

struct ControllerSettings {
  BackendChoice backend = BackendChoice::kCpu;  ///< cpu | cuda | auto
  int rollouts = 2700;                ///< K
  int horizon = 150;                  ///< T
  double dt = 0.02;                   ///< prediction step [s]
  double rate = 50.0;                 ///< control rate [Hz]
  double lambda = 0.02;               ///< inverse temperature (with kAdaptive: only in R = lambda Sigma^-1)
  /// fixed | adaptive: the temperature of the weights (see Temperature).
  Temperature temperature = Temperature::kFixed;
  /// kAdaptive: the effective sample size sought, as a fraction of K, in (0, 1].
  double ess_target = 0.01;
  /// kAdaptive: bounds of the chosen temperature (units of the costs S_k).
  double lambda_min = 1e-6, lambda_max = 1e9;
  /// kAdaptive: bisection steps on log lambda between the bounds per update.
  static constexpr int kTemperatureSteps = 24;
  double nu = 1000.0;                 ///< exploration variance factor
  NoiseConvention noise_convention = NoiseConvention::kPaper;  ///< paper | williams
  Weighting weighting = Weighting::kTotalCost;                 ///< total_cost | cost_to_go
  int iterations = 1;                 ///< optimizer iterations per control step
  bool nominal_rollout = true;        ///< rollout 0 uses the unperturbed sequence
  TailInit tail_init = TailInit::kNominal;  ///< zero | repeat | nominal (the dynamics' nominal input)
  int threads = 0;                    ///< CPU threads, 0 = all cores
  std::int64_t seed = 1;              ///< base seed (a trial adds its index)
  /// Failsafe when no fresh state arrives for state_timeout seconds:
  /// nominal (Dynamics::nominal_control()), stop (publish nothing), or one of
  /// Dynamics::failsafe_modes() (resolved when the pipeline is built).
  double state_timeout = 0.5;
  std::string failsafe = "nominal";
  /// Factor on the control terms 1/2 u'Ru + (1 - 1/nu)/2 du'R du + u'R du (R = lambda Sigma^-1).
  /// 1 = the paper. Their spread over rollouts does not scale with lambda (in the exponent it is
  /// u'Sigma^-1 du etc.), so with a large nominal input it can decide the weights
  /// alone; 0 drops them (weights from the state costs only).
  double control_cost_scale = 1.0;
  /// Record the states of this many sampled rollouts (evenly spaced over K,
  /// fixed at create()) for visualisation; 0 = off. See Optimizer::rollout_states().
  int visualize_rollouts = 0;
  /// CUDA backend: use the fused kernels plugins offer (a sampler writing the
  /// perturbed controls, a dynamics/cost pair rolling out and costing in one
  /// kernel, without storing the states). auto = where it pays (K >=
  /// kCudaFusionMinRollouts), on, off. The results are the same either way (to rounding).
  CudaFusion cuda_fusion = CudaFusion::kAuto;
  /// CUDA backend: replay the iteration as one captured CUDA graph; false
  /// enqueues the same work every iteration (the same numbers bit for bit).
  bool cuda_graph = true;
  /// CUDA backend, counter-based sampler, separate kernels: draw the next
  /// replay's first noise on a side branch of this replay; false draws every
  /// update's noise in the chain (the same numbers bit for bit).
  bool cuda_presample = true;
  /// CUDA backend: where the dynamics offers it for every cost of the
  /// pipeline (DynamicsCuda::can_fuse_costs), project, roll out and evaluate
  /// all the costs in one kernel; false launches the dynamics' and each
  /// cost's kernels (the same numbers bit for bit).
  bool cuda_fuse_costs = true;
  /// CUDA backend: cuda_fuse_costs applies up to this many rollouts; above,
  /// the separate kernels run (on an H100 they are the faster ones at
  /// K = 16384, the fused kernel at K <= 8192: docs/benchmarks.md).
  int cuda_fuse_costs_max_rollouts = 8192;
  /// CUDA backend: capture events between the stages so that last_times()
  /// has per-stage times (each event adds about a microsecond).
  bool cuda_stage_events = false;
  /// CUDA backend: poses of Reference::path kept on the device
  /// (DeviceBatch::path); a longer path keeps its first poses and is counted
  /// in OptimizerDiagnostics::path_truncated. CPU costs read Reference::path.
  int reference_path_capacity = 1024;

  /// Ranges of the timing fields and of their combinations (IsValid): a
  /// prediction step and a control period the loops can keep up with, a
  /// horizon of bounded length in seconds.
  static constexpr double kMinDt = 1e-5, kMaxDt = 10.0;          ///< dt [s]
  static constexpr double kMinRate = 0.01, kMaxRate = 10000.0;   ///< rate [Hz]
  static constexpr double kMaxHorizonSeconds = 3600.0;           ///< horizon * dt [s]
  static constexpr double kMaxStepsPerCycle = 1000.0;            ///< (1 / rate) / dt
  static constexpr double kMinStepsPerCycle = 1e-3;

  /// Declares every field with its default, range, unit and description
  /// (the same machinery plugins use; `mppi_plugins describe controller`).
  void declare(ParameterDeclarer& p);
  /// Cross-field checks (e.g. rate vs dt); one line on failure.
  bool IsValid(std::string* error) const;
};

}  // namespace mppi
