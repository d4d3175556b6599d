// mppi/cuda_fused.cuh - device functions of the core for fused plugin kernels.
//
// A dynamics that rolls out and costs in one kernel (DynamicsCuda::
// enqueue_fused_rollout) adds the core's control terms of each step with
// control_term() below: the function the core's own control-terms kernel
// calls, so the fused and the unfused paths give the same doubles. Include it
// from .cu files only (it needs nvcc).
#pragma once

#include <cuda_runtime.h>

#include "mppi/cuda.hpp"

namespace mppi::fused {

/// c0_t + (a du'R du + Ru_t'du), du = v_t - u_t, in the CPU backend's order
/// and precision (float terms without FMA contraction, double sum).
/// `vt(j)` returns the clamped control j of step t for this rollout.
template <class V>
__device__ __forceinline__ double control_term(const FusedControl& fc, int t, int nu, V vt) {
  const DeviceControlTerms* ct = fc.terms;
  const float a = ct->a;
  const float* ut = fc.u + t * nu;
  const float* rut = fc.Ru + t * nu;
  float lin = 0.f, quad = 0.f;
  if (ct->diagonal != 0) {
#pragma unroll
    for (int j = 0; j < kMaxControlDim; ++j) {
      if (j >= nu) break;
      const float du = __fsub_rn(vt(j), ut[j]);
      lin = __fadd_rn(lin, __fmul_rn(rut[j], du));
      quad = __fadd_rn(quad, __fmul_rn(__fmul_rn(ct->R[j * nu + j], du), du));
    }
  } else {
    for (int i = 0; i < nu; ++i) {
      float rdu = 0.f;
      for (int j = 0; j < nu; ++j) {
        const float duj = __fsub_rn(vt(j), ut[j]);
        rdu = __fadd_rn(rdu, __fmul_rn(ct->R[i * nu + j], duj));
      }
      const float dui = __fsub_rn(vt(i), ut[i]);
      lin = __fadd_rn(lin, __fmul_rn(rut[i], dui));
      quad = __fadd_rn(quad, __fmul_rn(dui, rdu));
    }
  }
  return __dadd_rn(fc.c0[t], static_cast<double>(__fadd_rn(__fmul_rn(a, quad), lin)));
}

}  // namespace mppi::fused
