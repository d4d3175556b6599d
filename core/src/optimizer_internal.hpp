// optimizer_internal.hpp - pieces shared by the CPU and CUDA optimizers
// (internal to mppi_core; not installed).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/optimizer.hpp"

namespace mppi {

/// Everything create() validated and derived once, shared by both backends.
struct ProblemSetup {
  int K = 0;        ///< active rollouts
  int Kp = 0;       ///< K padded to a multiple of kBlockLanes
  int blocks = 0;   ///< Kp / kBlockLanes
  int T = 0;
  int nx = 0;
  int nu = 0;
  float dt = 0.f;
  double lambda = 0.0;
  bool adaptive = false;      ///< temperature: adaptive
  double ess_goal = 0.0;      ///< adaptive: ess_target * K
  double log_lambda_lo = 0.0, log_lambda_hi = 0.0;  ///< adaptive: log of lambda_min, lambda_max
  int temperature_steps = 0;  ///< adaptive: bisection steps
  bool parameterized = false; ///< a parameterisation other than direct (theta sampled, not u)
  int param_steps = 0;        ///< its theta steps P (T without one)
  double nu_factor = 1.0;     ///< settings.nu
  bool williams = false;      ///< noise ~ N(0, nu Sigma)
  bool cost_to_go = false;    ///< per-step weights from the cost-to-go
  bool nominal_rollout = true;
  TailInit tail = TailInit::kNominal;
  int iterations = 1;
  std::uint64_t seed = 0;
  std::vector<double> sigma;  ///< configured Sigma (nu x nu, row-major), before the nu scale
  std::vector<double> R;      ///< lambda * Sigma^-1 (nu x nu, row-major)
  bool r_diagonal = true;     ///< R has no off-diagonal entries
  std::vector<float> lo, hi;  ///< dynamics' control bounds
  std::vector<float> nominal_u;  ///< dynamics' nominal input
  int history_length = 0;     ///< smoother->history_length()
  std::vector<int> vis_index; ///< recorded rollouts (visualize_rollouts): floor(r K / N), ascending
  bool cuda_fusion = false;   ///< cuda: use the plugins' fused kernels (cuda_fusion, auto resolved)
  bool cuda_graph = true;     ///< cuda: replay one captured graph (false: enqueue every iteration)
  bool cuda_presample = true; ///< cuda: draw the next replay's first noise ahead where possible
  bool cuda_fuse_costs = true; ///< cuda: rollout and every cost in the dynamics' kernel where offered
  bool cuda_stage_events = false;  ///< cuda: events between the stages (StageTimes per stage)
  int path_capacity = 0;      ///< cuda: poses of Reference::path on the device
};

/// Validates settings and plugins (one line in *error on failure) and fills *out.
bool prepare_problem(const ControllerSettings& settings, const PipelinePlugins& plugins,
                     ProblemSetup* out, std::string* error);

/// Normalised weights w[k] = exp(-(S[k] - S_min)/lambda) / sum over the n
/// entries of S (fixed order, double). Non-finite S get weight 0. Returns the
/// number of finite entries; when it is 0 every w is 0 and *s_min, *mean, *ess
/// are 0. Otherwise *s_min, *mean (over finite), *ess = 1 / sum w^2.
int compute_weights(const double* S, int n, double lambda, double* w, double* s_min,
                    double* mean, double* ess);

/// temperature: adaptive. The temperature for the n totals S: bisection on
/// log lambda in [log_lo, log_hi], `steps` halvings, keeping the upper end
/// when ESS(lambda) = (sum e_k)^2 / sum e_k^2, e_k = exp(-(S_k - S_min)/lambda)
/// over the finite S_k (rollout order, double), reaches `goal`. Returns
/// exp(upper end): the smallest lambda on the bisection's grid that meets the
/// goal, lambda_max when none does (or no S is finite), about lambda_min when
/// lambda_min does. Terms e_k < exp(-40) are left out of the sums (each below
/// 2^-55 of z >= 1). `scratch`: n doubles (overwritten). The CUDA kernels
/// evaluate the same steps (block sums, every term).
double adaptive_temperature(const double* S, int n, double goal, double log_lo, double log_hi, int steps,
                            double* scratch);

std::unique_ptr<Optimizer> create_cpu_optimizer(const ControllerSettings& settings,
                                                const PipelinePlugins& plugins,
                                                const ProblemSetup& setup, std::string* error,
                                                Logger* logger);

/// Implemented in core/src/cuda/ and linked only when MPPI_WITH_CUDA is
/// defined (Optimizer::create calls it only then). May call prepare_problem().
std::unique_ptr<Optimizer> create_cuda_optimizer(const ControllerSettings& settings,
                                                 const PipelinePlugins& plugins, std::string* error,
                                                 Logger* logger);

}  // namespace mppi
