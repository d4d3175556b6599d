// update_buffers.hpp - the device buffers of the MPPI update on the GPU
// (controls, states, costs, weights, the nominal sequence and its history,
// the reductions' partials), owned by the CUDA optimizer, sized at creation.
// Layout: SoA with stride S (padded K), element (t, i, k) at (t * dim + i) * S + k.
#pragma once

#include <string>

#include "cuda/cuda_check.hpp"
#include "cuda/device_buffer.hpp"
#include "cuda/kernels/types.hpp"
#include "cuda/launch_plan.hpp"
#include "optimizer_internal.hpp"

namespace mppi::cuda_backend {

struct UpdateBuffers {
  DeviceBuffer<float> v;             ///< controls v, T x nu x S
  DeviceBuffer<double> cost;         ///< step costs, T x S
  DeviceBuffer<double> upart;        ///< update slices, T x chunks x nu
  DeviceBuffer<unsigned int> counters;  ///< per step: slices done; [T]: weight blocks done
  DeviceBuffer<Reduced> red;         ///< W and the finite count
  DeviceBuffer<double> term, total, w;  ///< terminal costs, totals S_k, weights (S each)
  DeviceBuffer<float> u, keep, Ru;   ///< nominal sequence, its copy after the update, R u_t (T x nu)
  DeviceBuffer<double> c0;           ///< 1/2 u_t'R u_t (T)
  DeviceBuffer<ControlTerms> ct;     ///< R, a
  DeviceBuffer<float> nominal;       ///< the dynamics' nominal input (nu)
  DeviceBuffer<float> hist;          ///< executed controls, max(H, 1) x nu
  DeviceBuffer<int> hist_len;        ///< how many are valid
  DeviceBuffer<double> pmin, psum, pwsum, pw2sum;  ///< partials (nparts each)
  DeviceBuffer<int> pfinite;
  DeviceBuffer<int> vis_idx;         ///< recorded rollouts: their indices
  DeviceBuffer<float> vis;           ///< and their states, N x (T+1) x nx
  PinnedBuffer<float> h_vis;         ///< pinned copy (on request)
  DeviceBuffer<float> x;             ///< states, (T+1) x nx x S (when stored)
  DeviceBuffer<double> ctl;          ///< control terms, T x S (their own kernel only)
  DeviceBuffer<float> eps;           ///< noise drawn ahead, T x nu x S

  /// The update's buffers (everything but the recorded rollouts, x, ctl, eps).
  bool allocate(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes, std::string* error);
  /// The recorded rollouts (plan.vis_n > 0) and their indices, uploaded.
  bool allocate_recorded(const ProblemSetup& ps, const LaunchPlan& plan, const CudaCheck& check,
                         std::string* error);
  /// What the fused flags of `plan` decide: x, ctl and eps where needed.
  bool allocate_planned(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes,
                        std::string* error);
  /// R, a, the nominal input; the update counters cleared.
  bool upload_constants(const ProblemSetup& ps, const CudaCheck& check, std::string* error);

  Partials partials() const { return {pmin.get(), psum.get(), pfinite.get(), pwsum.get(), pw2sum.get()}; }
  /// The control terms as a fused rollout reads them.
  FusedControl fused_control() const { return {ct.get(), u.get(), Ru.get(), c0.get()}; }
};

}  // namespace mppi::cuda_backend
