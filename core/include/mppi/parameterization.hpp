// mppi/parameterization.hpp - what the optimizer samples: the control
// parameterisation, between the sampler and the dynamics.
//
// The optimizer keeps a nominal parameter sequence theta (steps() x nu,
// contiguous per step) and perturbs it with the sampler's noise (the sampler
// draws steps() x nu values per rollout, so Sigma is in theta's units). The
// parameterisation maps each rollout's theta to its control sequence u
// (T x nu) before the projection and the rollout. The control terms
// 1/2 theta'R theta + (1 - 1/nu)/2 dtheta'R dtheta + theta'R dtheta
// (R = lambda Sigma^-1) are evaluated in theta space on the unprojected
// perturbation, the update theta += sum_k w_k dtheta_k is in theta space,
// and the nominal control sequence is to_controls(theta), smoothed (the
// smoother sees only that output) and projected. shift() and warm starts
// (from_controls()) work in theta space.
//
// `direct` (theta = u, identity() true) is the optimizer's own path: the
// results are those of a pipeline without a parameterisation, bit for bit.
// A pipeline without a `parameterization:` section uses that path too.
// Other parameterisations run on the CPU backend, and on the CUDA backend
// when cuda() gives their device half (ParameterizationCuda below; null:
// `backend: cuda` is refused, `auto` falls back to the CPU); weighting:
// cost_to_go needs `direct` (per-step weights have no meaning for knots).
#pragma once

#include <string>

#include "mppi/cuda.hpp"  // kMaxControlDim
#include "mppi/plugin.hpp"
#include "mppi/types.hpp"

namespace mppi {

/// The device half of a parameterisation (the CUDA backend's hook; the rules
/// of CudaPart and its enqueue_*() calls in mppi/cuda.hpp hold). The CUDA
/// optimizer keeps theta on the device and, per update: the sampler draws
/// steps() x nu values per rollout into theta_k (a DeviceBatch whose horizon
/// is steps()), theta_k = theta + eps_k, then enqueue_to_controls() gives v_k
/// (T x nu x stride), which is projected and rolled out; the control terms
/// are taken on theta_k, enqueue_control_cost() adds to them; the update is
/// in theta space and enqueue_to_controls() on one lane maps the nominal.
/// Every call gives the floats of the CPU calls of the same name (the parity
/// tests compare them). prepare() gets the optimizer's batch (horizon T).
class ParameterizationCuda : public CudaPart {
 public:
  /// Captured: u(t, j, k) for t < b.horizon (T) from theta(p, j, k) for
  /// p < steps(), every lane k < b.stride (both SoA with stride b.stride);
  /// `anchor`: nu floats in device memory, read at replay time.
  virtual void enqueue_to_controls(const DeviceBatch& b, const float* theta, const float* anchor, float* u,
                                   CudaStream stream) = 0;
  /// Captured: adds control_cost() of the projected u (T x nu x stride) to
  /// step(t, k) = step[t * b.stride + k] (double, k < b.stride). Default: nothing.
  virtual void enqueue_control_cost(const DeviceBatch& b, const float* u, const float* anchor, double* step,
                                    CudaStream stream) {
    (void)b; (void)u; (void)anchor; (void)step; (void)stream;
  }
  /// Not captured: launched by Optimizer::shift() on the optimizer's stream
  /// (not waited for; no allocation, no synchronisation): shift() of theta
  /// (steps() x nu, device) in place, `tail` nu floats in device memory.
  virtual void enqueue_shift(float* theta, const float* tail, CudaStream stream) = 0;
};

class Parameterization : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kParameterization; }

  /// Called by the core after init() and before use (the pipeline builder and
  /// Optimizer::create(); calling it again with the same sizes changes
  /// nothing): the horizon T, the control size nu, the step dt [s]. Returns
  /// false with a one-line reason naming the parameter when the
  /// parameterisation cannot serve them (e.g. more knots than steps, a
  /// per-channel list whose size is not nu). Not hot path; may allocate.
  virtual bool bind(int horizon, int nu, float dt, std::string* error) = 0;

  /// Parameter steps P (theta is P x nu), 1 <= P <= T. Valid after bind().
  virtual int steps() const = 0;

  /// True when theta is u itself (`direct`): the core runs its own path.
  virtual bool identity() const { return false; }

  /// Hot path. u(t, j, l) for t < T from theta(p, j, l) for p < steps(),
  /// every lane of the views (u.steps == T, theta.steps == steps(), same
  /// lanes). `anchor`: nu values, the last command sent (after reset(), the
  /// sequence's u_0), for parameterisations relative to it. Must not
  /// allocate, lock or log.
  virtual void to_controls(const BatchView<const float>& theta, const float* anchor,
                           const BatchView<float>& u) const = 0;

  /// Hot path. Adds the parameterisation's own cost of the projected controls
  /// u (T steps) to step[t * lanes + l] (double, lanes contiguous per step),
  /// e.g. the action smoothness of `smooth`. Default: nothing.
  virtual void control_cost(const BatchView<const float>& u, const float* anchor, double* step) const {
    (void)u; (void)anchor; (void)step;
  }

  /// Once per control cycle, after u_0 was executed: theta (P x nu,
  /// contiguous per step) moved by one control step dt in place. `tail`: the
  /// value the last control takes (controller.tail_init), nu values. Not hot
  /// path, but must not allocate.
  virtual void shift(float* theta, const float* tail) const = 0;

  /// theta (P x nu) that reproduces u (T x nu) as well as the
  /// parameterisation can, relative to `anchor` (reset, warm start). Must not
  /// allocate.
  virtual void from_controls(const float* u, const float* anchor, float* theta) const = 0;

  /// The device half (valid after bind()), null without one. from_controls()
  /// stays on the host: the CUDA optimizer uploads its result on reset().
  virtual ParameterizationCuda* cuda() { return nullptr; }
  bool has_cuda() const override { return const_cast<Parameterization*>(this)->cuda() != nullptr; }
};

}  // namespace mppi
