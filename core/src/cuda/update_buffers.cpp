#include "cuda/update_buffers.hpp"

#include <cuda_runtime.h>

#include <algorithm>
#include <cstring>

namespace mppi::cuda_backend {

bool UpdateBuffers::allocate(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes,
                             std::string* error) {
  const int T = ps.T, nu = ps.nu, S = plan.S;
  const std::size_t nv = static_cast<std::size_t>(T) * nu * S;
  const std::size_t np = static_cast<std::size_t>(plan.nparts);
  return v.allocate(nv, "controls v (T x nu x K)", sizes, error) &&
         cost.allocate(static_cast<std::size_t>(T) * S, "step costs (T x K, double)", sizes, error) &&
         upart.allocate(static_cast<std::size_t>(T) * plan.chunks * nu, "update slices", sizes, error) &&
         counters.allocate(static_cast<std::size_t>(T) + 1, "update counters", sizes, error) &&
         red.allocate(1, "reduced weights", sizes, error) && term.allocate(S, "terminal costs", sizes, error) &&
         total.allocate(S, "total costs", sizes, error) && w.allocate(S, "weights", sizes, error) &&
         u.allocate(static_cast<std::size_t>(T) * nu, "u", sizes, error) &&
         keep.allocate(static_cast<std::size_t>(T) * nu, "u copy", sizes, error) &&
         Ru.allocate(static_cast<std::size_t>(T) * nu, "Ru", sizes, error) && c0.allocate(T, "c0", sizes, error) &&
         ct.allocate(1, "control terms", sizes, error) && nominal.allocate(nu, "nominal input", sizes, error) &&
         hist.allocate(static_cast<std::size_t>(std::max(ps.history_length, 1)) * nu, "history", sizes, error) &&
         hist_len.allocate(1, "history length", sizes, error) && pmin.allocate(np, "partials", sizes, error) &&
         psum.allocate(np, "partials", sizes, error) && pfinite.allocate(np, "partials", sizes, error) &&
         pwsum.allocate(np, "partials", sizes, error) && pw2sum.allocate(np, "partials", sizes, error);
}

bool UpdateBuffers::allocate_recorded(const ProblemSetup& ps, const LaunchPlan& plan, const CudaCheck& check,
                                      std::string* error) {
  if (plan.vis_n == 0) return true;
  const std::size_t nvis = static_cast<std::size_t>(plan.vis_n) * (ps.T + 1) * ps.nx;
  if (!vis_idx.allocate(plan.vis_n, "recorded rollout indices", check.sizes(), error) ||
      !vis.allocate(nvis, "recorded rollouts (visualize_rollouts x (T+1) x nx)", check.sizes(), error) ||
      !h_vis.allocate(nvis, "recorded rollouts", check.sizes(), error) ||
      !check(cudaMemcpy(vis_idx.get(), ps.vis_index.data(), sizeof(int) * plan.vis_n, cudaMemcpyHostToDevice),
             "uploading the recorded rollout indices", error))
    return false;
  std::memset(h_vis.get(), 0, sizeof(float) * nvis);
  return true;
}

bool UpdateBuffers::allocate_planned(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes,
                                     std::string* error) {
  const int T = ps.T, S = plan.S;
  const std::size_t nv = static_cast<std::size_t>(T) * ps.nu * S;
  const std::size_t nxs = static_cast<std::size_t>(T + 1) * ps.nx * S;
  // States: not needed by a fused rollout unless rollouts are recorded; the
  // control terms' buffer only by their own kernel.
  if (plan.stores_states() && !x.allocate(nxs, "states x (T+1 x nx x K)", sizes, error)) return false;
  if (plan.control_terms_kernel() &&
      !ctl.allocate(static_cast<std::size_t>(T) * S, "control terms (T x K, double)", sizes, error))
    return false;
  if (plan.presample && !eps.allocate(nv, "noise drawn ahead (T x nu x K)", sizes, error)) return false;
  return true;
}

bool UpdateBuffers::upload_constants(const ProblemSetup& ps, const CudaCheck& check, std::string* error) {
  const int nu = ps.nu;
  ControlTerms c{};
  for (int i = 0; i < nu * nu; ++i) {
    c.R[i] = static_cast<float>(ps.R[i]);
    c.Rd[i] = ps.R[i];
  }
  c.a = 0.5f * (1.0f - 1.0f / static_cast<float>(ps.nu_factor));
  c.diagonal = ps.r_diagonal ? 1 : 0;
  return check(cudaMemcpy(ct.get(), &c, sizeof c, cudaMemcpyHostToDevice), "uploading constants", error) &&
         check(cudaMemcpy(nominal.get(), ps.nominal_u.data(), sizeof(float) * nu, cudaMemcpyHostToDevice),
               "uploading constants", error) &&
         check(cudaMemset(counters.get(), 0, sizeof(unsigned int) * (ps.T + 1)), "clearing the update counters",
               error);
}

}  // namespace mppi::cuda_backend
