// quadrotor_constants.hpp - what the quadrotor's hot loops derive from its
// parameters (reciprocals, inertia differences, the factors of the
// rotor-speed-space projection), computed once per parameter set
// (QuadrotorDynamics::apply_members()) and read by the CPU lane loops
// (quadrotor_dynamics.cpp) and the CUDA kernels (quadrotor_cuda.cu) alike, so
// both paths use the same floats. Plain structs of floats: they are passed by
// value to vectorised loops and kernels.
#pragma once

#include "mppi/quadrotor/model.hpp"

namespace mppi {
namespace plugins {

/// The explicit Euler step: 1/m, g, 1/J and the inertia differences of
/// Euler's rotation equations (diagonal J).
struct QuadStepConstants {
  float inv_m, g, inv_jx, inv_jy, inv_jz, jyz, jzx, jxy;
};

/// The projection (F, tau) -> squared rotor speeds -> clamped -> back:
/// 1/kF, 1/(kF L), 1/(kF kM), their inverses and the bounds of w^2.
struct QuadProjectionConstants {
  float inv_kf, inv_kfl, inv_kfm, kf, kfl, kfm, s_lo, s_hi;
};

struct QuadConstants {
  QuadStepConstants step;
  QuadProjectionConstants projection;

  static QuadConstants from(const quad::Params<float>& P) {
    QuadConstants c{};
    c.step.inv_m = 1.f / P.mass;
    c.step.g = P.gravity;
    c.step.inv_jx = 1.f / P.Jxx;
    c.step.inv_jy = 1.f / P.Jyy;
    c.step.inv_jz = 1.f / P.Jzz;
    c.step.jyz = P.Jyy - P.Jzz;
    c.step.jzx = P.Jzz - P.Jxx;
    c.step.jxy = P.Jxx - P.Jyy;
    c.projection.inv_kf = 1.f / P.kF;
    c.projection.inv_kfl = 1.f / (P.kF * P.arm_length);
    c.projection.inv_kfm = 1.f / (P.kF * P.kM);
    c.projection.kf = P.kF;
    c.projection.kfl = P.kF * P.arm_length;
    c.projection.kfm = P.kF * P.kM;
    c.projection.s_lo = P.min_rotor_speed * P.min_rotor_speed;
    c.projection.s_hi = P.max_rotor_speed * P.max_rotor_speed;
    return c;
  }
};

}  // namespace plugins
}  // namespace mppi
