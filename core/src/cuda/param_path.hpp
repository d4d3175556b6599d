// param_path.hpp - the CUDA backend with a parameterisation other than
// `direct` (mppi/parameterization.hpp, ParameterizationCuda): theta lives on
// the device and every update of a replay works in theta space, as the CPU
// backend's (optimizer_cpu.cpp) does:
//   sampler->enqueue_sample          eps (P x nu x Kp) into theta_k (a batch of horizon P)
//   perturb                          theta_k = theta + eps (rollout 0: theta), the control
//                                    constants of theta (P steps); the costs zeroed
//   par->enqueue_to_controls         v_k (T x nu x Kp) from theta_k and the anchor
//   dynamics clamp, rollout          as without a parameterisation
//   | side branch: control terms     of theta_k about theta (steps < P; 0 beyond), then
//                                    par->enqueue_control_cost of the projected v_k
//   costs, totals, temperature, weights as without
//   update                           theta_p += sum_k w_k (theta_kp - theta_p) / W (P steps)
//   par->enqueue_to_controls         u = to_controls(theta) on one lane (the last update
//                                    also copies it to the core's `keep`: finish restores it
//                                    when no update of the replay was accepted)
// The fused kernels, the staged totals and the noise drawn ahead are not
// used on this path (they work on u). The rest of the replay (smoother,
// clamp of u, finish) is the core's. shift(): tail and anchor on the device
// (launch_param_tail), the core's shift of u and the history, then the
// parameterisation's shift of theta and the map of u.
#pragma once

#include <cuda_runtime.h>

#include <string>

#include "cuda/device_buffer.hpp"
#include "cuda/launch_plan.hpp"
#include "mppi/parameterization.hpp"
#include "optimizer_internal.hpp"

namespace mppi::cuda_backend {

/// The device state of the theta-space path (owned by the CUDA optimizer).
struct ParamBuffers {
  ParameterizationCuda* cuda = nullptr;  ///< the parameterisation's device half
  int P = 0;                             ///< theta steps
  DeviceBuffer<float> theta;             ///< nominal theta, P x nu
  DeviceBuffer<float> th;                ///< perturbed theta_k, P x nu x S
  DeviceBuffer<float> keep;              ///< the update kernel's copy of theta (unused after it)
  DeviceBuffer<float> anchor;            ///< the last command sent, nu
  DeviceBuffer<float> tail;              ///< shift()'s tail value, nu

  bool allocate(const ProblemSetup& ps, const LaunchPlan& plan, const std::string& sizes, std::string* error);
};

/// Optimizer::shift() with a parameterisation, before launch_shift() moves u
/// (one block): tail = the tail_init value of u_{T-1} (TailInit as an int:
/// zero, the nominal input, or u_{T-1} itself), anchor = `executed` (the
/// command sent).
void launch_param_tail(cudaStream_t s, int T, int nu, int tail_rule, const float* nominal, const float* u,
                       const float* executed, float* tail, float* anchor);

}  // namespace mppi::cuda_backend
