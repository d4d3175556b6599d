// Model of the spike's plugins, shared by their CPU and CUDA halves and by the
// test's reference: a planar double integrator x = [px py vx vy], u = [ax ay],
// explicit Euler, accelerations clamped to +-amax; cost to a goal.
#pragma once
#if defined(__CUDACC__)
#define MPPI_SPIKE_HD __host__ __device__
#else
#define MPPI_SPIKE_HD
#endif

namespace mppi_spike {

inline constexpr int kNx = 4;
inline constexpr int kNu = 2;

MPPI_SPIKE_HD inline float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

/// One Euler step of one rollout (x, u, out: contiguous vectors).
MPPI_SPIKE_HD inline void step(const float* x, const float* u, float dt, float* out) {
  out[0] = x[0] + x[2] * dt;
  out[1] = x[1] + x[3] * dt;
  out[2] = x[2] + u[0] * dt;
  out[3] = x[3] + u[1] * dt;
}

/// Running state cost against goal (gx, gy).
MPPI_SPIKE_HD inline float cost(float px, float py, float vx, float vy, float gx, float gy, float wv) {
  const float dx = px - gx, dy = py - gy;
  return dx * dx + dy * dy + wv * (vx * vx + vy * vy);
}

}  // namespace mppi_spike
