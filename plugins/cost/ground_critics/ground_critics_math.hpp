// ground_critics_math.hpp - the per-step terms of the ground-robot critics,
// shared by the CPU path (ground_critics.cpp) and the device kernel
// (ground_critics_cuda.cu): one definition of every formula, compiled by g++
// and by nvcc (with --fmad=false, so that both evaluate the same operations).
//
// Every critic is written as Nav2 MPPI scores a trajectory,
//     score = (cost_weight * A)^cost_power,   A = sum over t of c_t >= 0,
// with c_t the raw term of step t (a mean's 1/T or an integral's dt
// included). The per-step cost written for step t is
//     c_t * cost_weight^p * A^(p-1),
// so the steps of a rollout sum to its Nav2 score (path_follow scores the
// final pose only: a terminal cost).
#pragma once

#include <cmath>
#include <cstdint>

#if defined(__CUDACC__)
#define MPPI_GC_HD __host__ __device__ __forceinline__
#else
#define MPPI_GC_HD inline
#endif

namespace mppi::ground {

enum Kind : std::int32_t {
  kConstraint = 0,
  kGoal,
  kGoalAngle,
  kPathFollow,
  kPathAlign,
  kPathAngle,
  kPreferForward,
  kTwirling,
  kVelocityDeadband,
};

/// How the critic's activation (threshold_to_consider and the like) is decided.
enum Gate : std::int32_t {
  kGateNone = 0,  ///< always on
  kGateHost,      ///< decided once per cycle on the host: `active` holds it
  kGateLane,      ///< per rollout, from its first predicted pose (gate_open())
};

/// Which side of the threshold the critic is on.
enum Sense : std::int32_t {
  kActiveNear = 0,  ///< on while the vehicle is within the threshold of the goal
  kActiveFar,       ///< on while it is not
};

/// Nav2's PathAngleCritic modes.
enum PathAngleMode : std::int32_t {
  kForwardPreference = 0,
  kNoDirectionalPreference = 1,
  kConsiderFeasiblePathOrientations = 2,
};

/// Where a velocity element lives.
enum Source : std::int32_t { kAbsent = 0, kFromState, kFromControl };

/// Everything a critic's terms read: constant indices and parameters and the
/// per-cycle values derived from the Reference. Plain data: copied as a
/// whole into the CUDA half's refresh slice before every replay.
struct CriticParams {
  std::int32_t kind = kConstraint;
  std::int32_t power = 1;        ///< cost_power
  float weight = 1.f;            ///< cost_weight
  float dt = 0.f;                ///< controller step [s]
  std::int32_t ix = -1, iy = -1, iyaw = -1;  ///< pose elements of the state
  std::int32_t vsrc[3] = {kAbsent, kAbsent, kAbsent};  ///< vx, vy, wz: Source
  std::int32_t vidx[3] = {-1, -1, -1};                 ///< their element index
  // activation
  std::int32_t gate = kGateNone;
  std::int32_t sense = kActiveNear;
  std::int32_t active = 1;       ///< kGateHost: the cycle's decision
  float threshold = 0.f;         ///< [m] compared with the distance to the goal
  // goal: the path's last pose, or Reference::goal without a path
  float gx = 0.f, gy = 0.f, gyaw = 0.f;
  // constraint
  float vx_max = 0.f, vx_min = 0.f, vy_max = 0.f, wz_max = 0.f;
  // velocity_deadband
  float deadband[3] = {0.f, 0.f, 0.f};
  // goal_angle
  std::int32_t symmetric = 0;
  // path_follow, path_angle: the path pose the trajectories are scored against
  float tx = 0.f, ty = 0.f, tyaw = 0.f;
  std::int32_t mode = kForwardPreference;
  float max_angle = 0.f;
  // path_align
  std::int32_t path_start = 0;   ///< first pose of the path still ahead of the vehicle
  std::int32_t path_size = 0;    ///< poses in the critic's copy of the path
  std::int32_t point_step = 1;   ///< trajectory_point_step
  std::int32_t use_orientations = 0;
  /// 1: the model predicts through a command delay (a `delay_pending` state element), so the
  /// first predicted state lies the delay's travel ahead of the vehicle: the path_align walk
  /// then starts at the vehicle's path pose (path_start), not at the first predicted state.
  std::int32_t walk_from_path = 0;
};

constexpr float kPi = 3.14159265358979323846f;
constexpr float kHalfPi = 1.57079632679489661923f;

/// max and min as selects (GCC vectorises these, not fmaxf/fminf); NaN in
/// `a` gives `b`, as max_of(a, b) does.
MPPI_GC_HD float max_of(float a, float b) { return a > b ? a : b; }
MPPI_GC_HD float min_of(float a, float b) { return a < b ? a : b; }

/// a reduced to about [-pi, pi]: a - 2 pi round(a / (2 pi)), the rounding
/// done by adding and removing 1.5 * 2^23 (no floor: the lane loops
/// vectorise with SSE2). Float rounding may leave the result a few 1e-7
/// beyond +-pi; the critics use its magnitude. Needs strict float semantics.
MPPI_GC_HD float wrap_angle(float a) {
  const float kInvTwoPi = 0.159154943091895336f, kTwoPi = 6.28318530717958648f, kRound = 12582912.f;
  float r = a * kInvTwoPi;
  r = r > 1.0e6f ? 1.0e6f : (r < -1.0e6f ? -1.0e6f : r);
  const float n = (r + kRound) - kRound;
  return a - n * kTwoPi;
}

/// cost_weight^p * A^(p-1): the factor from raw step terms to per-step costs.
MPPI_GC_HD float power_factor(float weight, int power, float total) {
  float f = weight;
  for (int i = 1; i < power; ++i) f = f * (weight * total);
  return f;
}

/// The angle between a pose's heading and the bearing from it to (tx, ty), as
/// the path_angle mode reads it: forward only; the heading or its reverse,
/// whichever is closer; or the bearing reversed where it points against the
/// path's heading tyaw at the target (the path asks for reverse motion).
MPPI_GC_HD float bearing_error(float x, float y, float yaw, float tx, float ty, float tyaw, int mode) {
  float bearing = atan2f(ty - y, tx - x);
  if (mode == kConsiderFeasiblePathOrientations && fabsf(wrap_angle(tyaw - bearing)) > kHalfPi)
    bearing = wrap_angle(bearing + kPi);
  float a = fabsf(wrap_angle(bearing - yaw));
  if (mode == kNoDirectionalPreference) a = min_of(a, kPi - a);
  return a;
}

/// The activation of a critic seen from a pose (the vehicle's, or a rollout's
/// first predicted one): the threshold test on the distance to the goal and,
/// for path_angle, the angle to the target above max_angle_to_furthest.
MPPI_GC_HD bool gate_open(const CriticParams& P, float x, float y, float yaw) {
  const float dx = x - P.gx, dy = y - P.gy;
  const bool near = dx * dx + dy * dy < P.threshold * P.threshold;
  bool open = P.sense == kActiveNear ? near : !near;
  if (open && P.kind == kPathAngle) open = !(bearing_error(x, y, yaw, P.tx, P.ty, P.tyaw, P.mode) < P.max_angle);
  return open;
}

/// Raw term c_t of critic K (one without memory along the rollout: all but
/// path_align and path_follow) at the pose reached by step t and the
/// velocities of step t; inv_T = 1 / horizon.
template <int K>
MPPI_GC_HD float term(const CriticParams& P, float x, float y, float yaw, float vx, float vy, float wz,
                      float inv_T) {
  if constexpr (K == kConstraint) {
    float e = max_of(vx - P.vx_max, 0.f) + max_of(P.vx_min - vx, 0.f);
    if (P.vsrc[1] != kAbsent) e = e + max_of(fabsf(vy) - P.vy_max, 0.f);
    if (P.vsrc[2] != kAbsent) e = e + max_of(fabsf(wz) - P.wz_max, 0.f);
    return e * P.dt;
  } else if constexpr (K == kGoal) {
    const float dx = x - P.gx, dy = y - P.gy;
    return sqrtf(dx * dx + dy * dy) * inv_T;
  } else if constexpr (K == kGoalAngle) {
    float a = fabsf(wrap_angle(P.gyaw - yaw));
    if (P.symmetric) a = min_of(a, fabsf(wrap_angle(P.gyaw + kPi - yaw)));
    return a * inv_T;
  } else if constexpr (K == kPathAngle) {
    return bearing_error(x, y, yaw, P.tx, P.ty, P.tyaw, P.mode) * inv_T;
  } else if constexpr (K == kPreferForward) {
    return max_of(-vx, 0.f) * P.dt;
  } else if constexpr (K == kTwirling) {
    return fabsf(wz) * inv_T;
  } else if constexpr (K == kVelocityDeadband) {
    float e = max_of(fabsf(P.deadband[0]) - fabsf(vx), 0.f);
    if (P.vsrc[1] != kAbsent) e = e + max_of(fabsf(P.deadband[1]) - fabsf(vy), 0.f);
    e = e + max_of(fabsf(P.deadband[2]) - fabsf(wz), 0.f);
    return e * P.dt;
  } else {
    return 0.f;
  }
}

/// term<K> for the critic's kind P.kind.
MPPI_GC_HD float step_term(const CriticParams& P, float x, float y, float yaw, float vx, float vy, float wz,
                           float inv_T) {
  switch (P.kind) {
    case kConstraint: return term<kConstraint>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kGoal: return term<kGoal>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kGoalAngle: return term<kGoalAngle>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kPathAngle: return term<kPathAngle>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kPreferForward: return term<kPreferForward>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kTwirling: return term<kTwirling>(P, x, y, yaw, vx, vy, wz, inv_T);
    case kVelocityDeadband: return term<kVelocityDeadband>(P, x, y, yaw, vx, vy, wz, inv_T);
    default: return 0.f;
  }
}

/// path_follow's score of a final pose: (cost_weight * distance to the target)^p.
MPPI_GC_HD float follow_terminal(const CriticParams& P, float x, float y) {
  const float dx = x - P.tx, dy = y - P.ty;
  const float d = sqrtf(dx * dx + dy * dy);
  return power_factor(P.weight, P.power, d) * d;
}

/// Number of sampled trajectory points path_align averages over, for horizon T.
MPPI_GC_HD int align_samples(const CriticParams& P, int T) { return T > 0 ? (T - 1) / P.point_step : 0; }

/// path_align's walk along one rollout: the trajectory is sampled every
/// point_step steps from its first predicted pose; at each sample the arc
/// length travelled since that first pose is matched with the arc length
/// along the path from path_start, and the sample's term is its distance to
/// that path pose (with the heading difference when use_path_orientations).
/// `path` holds path_size poses of 4 floats (x, y, z, yaw).
struct AlignWalk {
  float px = 0.f, py = 0.f;  ///< last sampled point
  float travelled = 0.f;     ///< arc length of the trajectory so far
  int j = 0;                 ///< path pose at or behind the matched arc length
  float arc_j = 0.f;         ///< arc length from path_start to pose j
  float arc_next = 0.f;      ///< ... to pose j + 1 (valid when j + 1 < path_size)
};

MPPI_GC_HD float path_seg(const float* path, int j) {
  const float dx = path[4 * (j + 1)] - path[4 * j], dy = path[4 * (j + 1) + 1] - path[4 * j + 1];
  return sqrtf(dx * dx + dy * dy);
}

MPPI_GC_HD void align_begin(const CriticParams& P, const float* path, int n, float x, float y, AlignWalk* w) {
  if (P.walk_from_path && P.path_start < n) {
    x = path[4 * P.path_start];
    y = path[4 * P.path_start + 1];
  }
  w->px = x;
  w->py = y;
  w->travelled = 0.f;
  w->j = P.path_start;
  w->arc_j = 0.f;
  w->arc_next = w->j + 1 < n ? path_seg(path, w->j) : 0.f;
}

/// The term of one sample at (x, y, yaw), already divided by the number of samples.
MPPI_GC_HD float align_sample(const CriticParams& P, const float* path, int n, float x, float y, float yaw,
                              float inv_samples, AlignWalk* w) {
  const float sx = x - w->px, sy = y - w->py;
  w->travelled = w->travelled + sqrtf(sx * sx + sy * sy);
  w->px = x;
  w->py = y;
  while (w->j + 1 < n && !(w->arc_next > w->travelled)) {
    w->j = w->j + 1;
    w->arc_j = w->arc_next;
    if (w->j + 1 < n) w->arc_next = w->arc_j + path_seg(path, w->j);
  }
  int m = w->j;
  if (w->j + 1 < n && w->arc_next - w->travelled < w->travelled - w->arc_j) m = w->j + 1;
  const float* q = path + 4 * m;
  const float dx = q[0] - x, dy = q[1] - y;
  float d2 = dx * dx + dy * dy;
  if (P.use_orientations) {
    const float dyaw = wrap_angle(yaw - q[3]);
    d2 = d2 + dyaw * dyaw;
  }
  return sqrtf(d2) * inv_samples;
}

}  // namespace mppi::ground
