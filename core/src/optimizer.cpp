// Optimizer::create(): validation shared by every backend, and backend dispatch.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <fmt/format.h>

#include "mppi/optimizer.hpp"
#include "optimizer_internal.hpp"

namespace mppi {

namespace {

std::string name_of(const Plugin& p, const char* role) {
  return p.instance_name().empty() ? std::string(role) : p.instance_name();
}

bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}

// "cpu, cuda, auto": the spellings of an enum-valued setting.
template <class E>
std::string choice_list() {
  std::string out;
  for (const auto& c : setting_choices<E>()) out += (out.empty() ? "" : ", ") + std::string(c.name);
  return out;
}

}  // namespace

namespace {
constexpr double kSkipExponent = 40.0;  // adaptive_temperature(): exp(-40) = 4.2e-18
}  // namespace

bool prepare_problem(const ControllerSettings& s, const PipelinePlugins& p, ProblemSetup* out,
                     std::string* error) {
  ProblemSetup& o = *out;
  if (s.rollouts < 1)
    return fail(error, fmt::format("controller.rollouts: K = {} but at least 1 rollout is needed; "
                                   "set controller.rollouts to a positive number (the paper uses 2700)",
                                   s.rollouts));
  if (s.horizon < 1)
    return fail(error, fmt::format("controller.horizon: T = {} but at least 1 step is needed; "
                                   "set controller.horizon to a positive number (the paper uses 150)",
                                   s.horizon));
  if (!(s.dt > 0) || !std::isfinite(s.dt))
    return fail(error, fmt::format("controller.dt: {} s is not a positive time step; set e.g. dt: 0.02",
                                   s.dt));
  if (s.dt < ControllerSettings::kMinDt || s.dt > ControllerSettings::kMaxDt)
    return fail(error, fmt::format("controller.dt: {} s is out of range [{:g}, {:g}] s; set e.g. dt: 0.02", s.dt,
                                   ControllerSettings::kMinDt, ControllerSettings::kMaxDt));
  if (s.horizon * s.dt > ControllerSettings::kMaxHorizonSeconds)
    return fail(error, fmt::format("controller.horizon: {} x dt {} s = {:g} s of prediction, more than {:g} s; "
                                   "lower horizon or dt", s.horizon, s.dt, s.horizon * s.dt,
                                   ControllerSettings::kMaxHorizonSeconds));
  if (!(s.lambda > 0) || !std::isfinite(s.lambda))
    return fail(error, fmt::format("controller.lambda: {} must be positive (inverse temperature, "
                                   "the paper uses 0.02)", s.lambda));
  if (!setting_name(s.temperature))
    return fail(error, fmt::format("controller.temperature: value {} is not one of {}",
                                   static_cast<int>(s.temperature), choice_list<Temperature>()));
  if (s.temperature == Temperature::kAdaptive) {
    if (!(s.ess_target > 0.0 && s.ess_target <= 1.0))
      return fail(error, fmt::format("controller.ess_target: {} is outside (0, 1]; it is the effective sample "
                                     "size sought as a fraction of the rollouts (e.g. 0.01)", s.ess_target));
    if (!(s.lambda_min > 0.0) || !(s.lambda_max > s.lambda_min) || !std::isfinite(s.lambda_max))
      return fail(error, fmt::format("controller.lambda_min {} / lambda_max {}: need 0 < lambda_min < lambda_max "
                                     "< inf (the bounds of the adaptive temperature)", s.lambda_min, s.lambda_max));
  }
  if (!(s.nu > 0) || !std::isfinite(s.nu))
    return fail(error, fmt::format("controller.nu: {} must be positive (exploration variance factor, "
                                   "the paper uses 1000)", s.nu));
  if (s.iterations < 1)
    return fail(error, fmt::format("controller.iterations: {} must be at least 1", s.iterations));
  if (!setting_name(s.noise_convention))
    return fail(error, fmt::format("controller.noise_convention: value {} is not one of {}",
                                   static_cast<int>(s.noise_convention), choice_list<NoiseConvention>()));
  if (!setting_name(s.weighting))
    return fail(error, fmt::format("controller.weighting: value {} is not one of {}", static_cast<int>(s.weighting),
                                   choice_list<Weighting>()));
  if (!setting_name(s.tail_init))
    return fail(error, fmt::format("controller.tail_init: value {} is not one of {}", static_cast<int>(s.tail_init),
                                   choice_list<TailInit>()));
  if (!setting_name(s.cuda_fusion))
    return fail(error, fmt::format("controller.cuda_fusion: value {} is not one of {}",
                                   static_cast<int>(s.cuda_fusion), choice_list<CudaFusion>()));
  if (s.reference_path_capacity < 0)
    return fail(error, fmt::format("controller.reference_path_capacity: {} must be >= 0",
                                   s.reference_path_capacity));
  if (s.visualize_rollouts < 0 || s.visualize_rollouts > s.rollouts)
    return fail(error, fmt::format("controller.visualize_rollouts: {} is outside 0..rollouts ({}); set it to "
                                   "at most controller.rollouts (0 = off)", s.visualize_rollouts, s.rollouts));
  if (s.threads < 0)
    return fail(error, fmt::format("controller.threads: {} must be >= 0 (0 = all cores)", s.threads));
  if (!p.dynamics) return fail(error, "optimizer: no dynamics plugin given");
  if (!p.sampler) return fail(error, "optimizer: no sampler plugin given");
  for (std::size_t c = 0; c < p.costs.size(); ++c) {
    if (!p.costs[c].cost) return fail(error, fmt::format("optimizer: cost #{} is null", c));
    if (!std::isfinite(p.costs[c].weight))
      return fail(error, fmt::format("{}: weight {} is not finite", name_of(*p.costs[c].cost, "cost"),
                                     p.costs[c].weight));
  }
  if (p.costs.empty())
    return fail(error, "optimizer: no cost plugin given; add at least one entry under costs:");

  const Dynamics& dyn = *p.dynamics;
  const int nx = dyn.nx(), nu = dyn.nu();
  const std::string dname = name_of(dyn, "dynamics");
  if (nx < 1 || nx > kMaxStateDim)
    return fail(error, fmt::format("{}: state size {} outside 1..{}", dname, nx, kMaxStateDim));
  if (nu < 1 || nu > kMaxControlDim)
    return fail(error, fmt::format("{}: control size {} outside 1..{}", dname, nu, kMaxControlDim));

  // Sampler covariance vs the dynamics' control size, symmetric positive definite.
  const std::string sname = name_of(*p.sampler, "sampler");
  std::vector<double> sigma = p.sampler->covariance();
  if (sigma.size() != static_cast<std::size_t>(nu) * nu) {
    const double side = std::sqrt(static_cast<double>(sigma.size()));
    const int n = static_cast<int>(side);
    return fail(error,
                n * n == static_cast<int>(sigma.size())
                    ? fmt::format("{}: covariance is {}x{} but dynamics '{}' has {} controls; give {} "
                                  "sigma values (or a {}x{} covariance)", sname, n, n, dname, nu, nu, nu, nu)
                    : fmt::format("{}: covariance has {} entries, not a square matrix; dynamics '{}' "
                                  "needs {}x{}", sname, sigma.size(), dname, nu, nu));
  }
  Eigen::MatrixXd S(nu, nu);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nu; ++j) {
      const double v = sigma[static_cast<std::size_t>(i) * nu + j];
      if (!std::isfinite(v))
        return fail(error, fmt::format("{}: covariance entry ({}, {}) is not finite", sname, i, j));
      S(i, j) = v;
    }
  if (!S.isApprox(S.transpose(), 1e-12) && (S - S.transpose()).cwiseAbs().maxCoeff() > 1e-12)
    return fail(error, fmt::format("{}: covariance is not symmetric; Sigma must equal its transpose", sname));
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success || !(llt.matrixL().toDenseMatrix().diagonal().minCoeff() > 0))
    return fail(error, fmt::format("{}: covariance is not positive definite; use positive sigma values "
                                   "(variances) or a symmetric positive definite matrix", sname));
  const Eigen::MatrixXd Rm =
      s.control_cost_scale * s.lambda * llt.solve(Eigen::MatrixXd::Identity(nu, nu));

  o.lo.assign(nu, 0.f);
  o.hi.assign(nu, 0.f);
  dyn.control_bounds(o.lo.data(), o.hi.data());
  for (int j = 0; j < nu; ++j) {
    if (std::isnan(o.lo[j]) || std::isnan(o.hi[j]) || o.lo[j] > o.hi[j]) {
      const auto& spec = dyn.control_spec().elements;
      const std::string el = j < static_cast<int>(spec.size()) ? spec[j].name : std::to_string(j);
      return fail(error, fmt::format("{}: control bound min ({}) > max ({}) for control '{}'; swap or "
                                     "correct the limits", dname, o.lo[j], o.hi[j], el));
    }
  }
  o.nominal_u.assign(nu, 0.f);
  dyn.nominal_control(o.nominal_u.data());

  o.param_steps = s.horizon;
  if (p.parameterization) {
    Parameterization& par = *p.parameterization;
    const std::string pname = name_of(par, "parameterization");
    std::string why;
    if (!par.bind(s.horizon, nu, static_cast<float>(s.dt), &why))
      return fail(error, fmt::format("{}: {}", pname, why));
    if (!par.identity()) {
      o.parameterized = true;
      o.param_steps = par.steps();
      if (o.param_steps < 1 || o.param_steps > s.horizon)
        return fail(error, fmt::format("{}: {} parameter steps, outside 1..horizon ({})", pname, o.param_steps,
                                       s.horizon));
      if (s.weighting == Weighting::kCostToGo)
        return fail(error, fmt::format("{}: controller.weighting 'cost_to_go' needs the direct parameterization "
                                       "(per-step weights of theta have no step to go with); use weighting: "
                                       "total_cost", pname));
    }
  }

  o.K = s.rollouts;
  o.Kp = (s.rollouts + kBlockLanes - 1) / kBlockLanes * kBlockLanes;
  o.blocks = o.Kp / kBlockLanes;
  o.T = s.horizon;
  o.nx = nx;
  o.nu = nu;
  o.dt = static_cast<float>(s.dt);
  o.lambda = s.lambda;
  o.adaptive = s.temperature == Temperature::kAdaptive;
  o.ess_goal = s.ess_target * s.rollouts;
  o.log_lambda_lo = std::log(s.lambda_min);
  o.log_lambda_hi = std::log(s.lambda_max);
  o.temperature_steps = ControllerSettings::kTemperatureSteps;
  o.nu_factor = s.nu;
  o.williams = s.noise_convention == NoiseConvention::kWilliams;
  o.cost_to_go = s.weighting == Weighting::kCostToGo;
  o.nominal_rollout = s.nominal_rollout;
  o.tail = s.tail_init;
  o.iterations = s.iterations;
  o.seed = static_cast<std::uint64_t>(s.seed);
  o.sigma = sigma;
  o.R.assign(static_cast<std::size_t>(nu) * nu, 0.0);
  o.r_diagonal = true;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nu; ++j) {
      const double v = (i == j) ? Rm(i, j) : 0.5 * (Rm(i, j) + Rm(j, i));
      o.R[static_cast<std::size_t>(i) * nu + j] = v;
      if (i != j && v != 0.0) o.r_diagonal = false;
    }
  o.vis_index.resize(static_cast<std::size_t>(s.visualize_rollouts));
  for (int r = 0; r < s.visualize_rollouts; ++r)
    o.vis_index[r] = static_cast<int>(static_cast<long long>(r) * s.rollouts / s.visualize_rollouts);
  o.history_length = p.smoother ? p.smoother->history_length() : 0;
  if (o.history_length < 0) o.history_length = 0;
  o.cuda_fusion = s.cuda_fusion == CudaFusion::kOn ||
                  (s.cuda_fusion == CudaFusion::kAuto && s.rollouts >= kCudaFusionMinRollouts);
  o.cuda_graph = s.cuda_graph;
  o.cuda_presample = s.cuda_presample;
  o.cuda_fuse_costs = s.cuda_fuse_costs && s.rollouts <= s.cuda_fuse_costs_max_rollouts;
  o.cuda_stage_events = s.cuda_stage_events;
  o.path_capacity = s.reference_path_capacity;
  return true;
}

int compute_weights(const double* S, int n, double lambda, double* w, double* s_min, double* mean,
                    double* ess) {
  double mn = std::numeric_limits<double>::infinity();
  double sum_finite = 0.0;
  int finite = 0;
  for (int k = 0; k < n; ++k) {
    if (std::isfinite(S[k])) {
      ++finite;
      sum_finite += S[k];
      if (S[k] < mn) mn = S[k];
    }
  }
  if (finite == 0) {
    for (int k = 0; k < n; ++k) w[k] = 0.0;
    *s_min = 0.0;
    *mean = 0.0;
    *ess = 0.0;
    return 0;
  }
  const double inv_lambda = 1.0 / lambda;
  double z = 0.0;
  for (int k = 0; k < n; ++k) {
    const double e = std::isfinite(S[k]) ? std::exp(-(S[k] - mn) * inv_lambda) : 0.0;
    w[k] = e;
    z += e;  // >= 1: the minimum contributes exp(0)
  }
  const double inv_z = 1.0 / z;
  double sq = 0.0;
  for (int k = 0; k < n; ++k) {
    w[k] *= inv_z;
    sq += w[k] * w[k];
  }
  *s_min = mn;
  *mean = sum_finite / finite;
  *ess = 1.0 / sq;
  return finite;
}

double adaptive_temperature(const double* S, int n, double goal, double log_lo, double log_hi, int steps,
                            double* scratch) {
  double mn = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k)
    if (std::isfinite(S[k]) && S[k] < mn) mn = S[k];
  if (!std::isfinite(mn)) return std::exp(log_hi);
  // d_k = S_k - S_min (+inf for non-finite S_k: weight 0).
  double* d = scratch;
  for (int k = 0; k < n; ++k) d[k] = std::isfinite(S[k]) ? S[k] - mn : std::numeric_limits<double>::infinity();
  double lo = log_lo, hi = log_hi;
  for (int i = 0; i < steps; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double inv_lambda = std::exp(-mid);
    // e_k below exp(-kSkipExponent) changes z (>= 1) by less than 2^-55 each: skipped.
    const double d_max = kSkipExponent * std::exp(mid);
    double z = 0.0, q = 0.0;
    for (int k = 0; k < n; ++k) {
      if (!(d[k] < d_max)) continue;
      const double e = std::exp(-d[k] * inv_lambda);
      z += e;
      q += e * e;
    }
    // z >= 1 and q >= 1 (the minimum contributes exp(0)): no division by zero.
    if (z * z >= goal * q) hi = mid; else lo = mid;
  }
  return std::exp(hi);
}

std::uint64_t estimate_optimizer_bytes(const ControllerSettings& s, int nx, int nu) {
  // In long double so that no product of the declared ranges overflows.
  const long double K = std::max(1, s.rollouts), T = std::max(1, s.horizon);
  const long double X = std::max(1, nx), U = std::max(1, nu);
  long double bytes = K * T * U * sizeof(float)            // noise / perturbed controls
                      + K * (T + 1) * X * sizeof(float)    // rollout states (GPU; CPU blocks stay smaller)
                      + K * 4 * sizeof(double);            // costs, weights and their copies
  if (s.weighting == Weighting::kCostToGo) bytes += 2 * K * T * sizeof(double);
  bytes += static_cast<long double>(std::max(0, s.visualize_rollouts)) * (T + 1) * X * sizeof(float);
  const long double cap = static_cast<long double>(std::numeric_limits<std::uint64_t>::max());
  return bytes >= cap ? std::numeric_limits<std::uint64_t>::max() : static_cast<std::uint64_t>(bytes);
}

std::uint64_t optimizer_memory_limit() {
  if (const char* env = std::getenv("MPPI_MAX_BUFFER_BYTES"); env && *env) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(env, &end, 10);
    if (end && *end == '\0' && v > 0) return v;
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return std::uint64_t{8} << 30;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 2;
}

bool check_optimizer_memory(const ControllerSettings& s, int nx, int nu, std::string* error) {
  const std::uint64_t need = estimate_optimizer_bytes(s, nx, nu), limit = optimizer_memory_limit();
  if (need <= limit) return true;
  if (error)
    *error = fmt::format("controller: rollouts {} x horizon {} with {} states and {} controls need about {} bytes "
                         "({:.1f} GiB) of rollout buffers, more than the limit of {} bytes ({:.1f} GiB, half the "
                         "physical memory or MPPI_MAX_BUFFER_BYTES); lower rollouts or horizon",
                         s.rollouts, s.horizon, nx, nu, need, need / 1073741824.0, limit, limit / 1073741824.0);
  return false;
}

std::unique_ptr<Optimizer> Optimizer::create(const ControllerSettings& settings,
                                             const PipelinePlugins& plugins, std::string* error,
                                             Logger* logger) {
  std::string why;
  ProblemSetup setup;
  if (!prepare_problem(settings, plugins, &setup, &why)) {
    if (error) *error = why;
    return nullptr;
  }
  const BackendChoice b = settings.backend;
  if (!setting_name(b)) {
    if (error)
      *error = fmt::format("controller.backend: value {} is not one of {}", static_cast<int>(b),
                           choice_list<BackendChoice>());
    return nullptr;
  }
  if (b == BackendChoice::kCuda || b == BackendChoice::kAuto) {
#if defined(MPPI_WITH_CUDA)
    // Every hot-path plugin must offer a GPU implementation.
    std::string missing;
    if (!plugins.dynamics->has_cuda()) missing = name_of(*plugins.dynamics, "dynamics");
    else if (!plugins.sampler->has_cuda()) missing = name_of(*plugins.sampler, "sampler");
    else if (plugins.smoother && !plugins.smoother->has_cuda()) missing = name_of(*plugins.smoother, "smoother");
    else if (setup.parameterized && !plugins.parameterization->has_cuda())
      missing = name_of(*plugins.parameterization, "parameterization");
    else
      for (const auto& c : plugins.costs)
        if (!c.cost->has_cuda()) { missing = name_of(*c.cost, "cost"); break; }
    if (!missing.empty()) {
      why = fmt::format("backend 'cuda' requested but plugin instance '{}' has no CUDA implementation; "
                        "use backend: cpu or a plugin built with CUDA support", missing);
    } else {
      auto opt = create_cuda_optimizer(settings, plugins, &why, logger);
      if (opt) return opt;
    }
    if (b == BackendChoice::kCuda) {
      if (error) *error = why;
      return nullptr;
    }
    if (logger) logger->info(fmt::format("backend auto: using cpu ({})", why));
#else
    if (b == BackendChoice::kCuda) {
      if (error)
        *error = "backend 'cuda' requested but this build has no CUDA support (configure with -DMPPI_CUDA=ON)";
      return nullptr;
    }
    if (logger) logger->info("backend auto: this build has no CUDA support, using cpu");
#endif
  }
  // The CPU backend's buffers are host memory: estimated and refused before
  // any is allocated (the CUDA backend names the device allocation that fails).
  if (!check_optimizer_memory(settings, setup.nx, setup.nu, error)) return nullptr;
  if (logger && settings.threads > 0) {
    const unsigned cores = std::thread::hardware_concurrency();
    if (cores > 0 && static_cast<unsigned>(settings.threads) > cores)
      logger->warn(fmt::format("controller.threads: {} worker threads on a machine with {} cores: they share the "
                               "cores and each iteration waits for the slowest; use threads: 0 (all cores) or at "
                               "most {}", settings.threads, cores, cores));
  }
  return create_cpu_optimizer(settings, plugins, setup, error, logger);
}

}  // namespace mppi
