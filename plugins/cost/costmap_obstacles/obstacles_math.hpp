// obstacles_math.hpp - the per-step arithmetic of the `obstacles` cost, shared
// by the CPU path (obstacles.cpp) and the device kernel (obstacles_cuda.cu):
// one definition, compiled by g++ and by nvcc (--fmad=false).
//
// Everything that depends on a cell's value alone is tabulated on the host
// (ObstacleTables, from the parameters): whether the value is a collision and
// the step term it contributes. The hot path is then a cell lookup (point or
// footprint) and a table read per step.
#pragma once

#include <cstdint>

#include "mppi/costmap2d/device_costmap.hpp"
#include "mppi/ground/models.hpp"

#if defined(__CUDACC__)
#define MPPI_OBS_HD __host__ __device__ __forceinline__
#else
#define MPPI_OBS_HD inline
#endif

namespace mppi::obstacles {

/// Most footprint vertices (a robot_radius circle is a 16-gon, as Nav2's).
constexpr int kMaxFootprint = 16;

/// Tables indexed by a cell value 0..255: [0] for the cell under the pose
/// (point cost), [1] for a footprint cost. `term[f][g][c]` is the raw step
/// term of value c for goal state g (0: away from the goal, 1: within
/// near_goal_distance: no repulsion), `collide[f][c]` 1 when c is a collision.
struct ObstacleTables {
  float term[2][2][256];
  std::uint8_t collide[2][256];
};

/// The cost's per-cycle values (plain data: copied whole into the CUDA
/// half's refresh slice before every replay).
/// Which Nav2 critic the tables describe.
constexpr std::int32_t kObstaclesCritic = 0;
constexpr std::int32_t kCostCritic = 1;

struct ObstacleParams {
  std::int32_t kind = kObstaclesCritic;
  std::int32_t point_step = 1;             ///< poses scored: t % point_step == 0 (CostCritic's trajectory_point_step)
  std::int32_t ix = 0, iy = 1, iyaw = -1;  ///< pose elements of the state
  std::int32_t power = 1;                  ///< cost_power
  std::int32_t consider_footprint = 0;
  std::int32_t footprint_size = 0;  ///< vertices in fp_x / fp_y
  float fp_x[kMaxFootprint] = {};   ///< footprint, robot frame [m]
  float fp_y[kMaxFootprint] = {};
  /// Point costs at or above this are checked with the footprint (Nav2's
  /// circumscribed cost; <= 0: always).
  float possible_collision_cost = 0.f;
  /// A colliding rollout's score before the power: critical_weight * collision_cost (CostCritic:
  /// collision_cost * cost_weight / 254 / poses scored).
  float collision_score = 0.f;
  // near-goal state: decided on the host (gate 1, `near` holds it) or per
  // rollout from its first predicted pose (gate 2)
  std::int32_t gate = 1;
  std::int32_t near = 0;
  float gx = 0.f, gy = 0.f;        ///< the goal
  float near_goal_distance = 0.f;  ///< [m]
  ObstacleTables tables;
};

constexpr std::int32_t kGateHost = 1;
constexpr std::int32_t kGateLane = 2;

/// Footprint cost at a pose, Nav2's FootprintCollisionChecker::footprintCost:
/// the maximum cell value along the footprint's edges (lines between the
/// vertices' cells), LETHAL_OBSTACLE when a vertex is off the map; stops at the
/// first lethal cell. `c`, `s`: cos and sin of the heading.
MPPI_OBS_HD std::uint8_t footprint_cost(const costmap2d::DeviceCostmapView& m, const ObstacleParams& P, float x,
                                        float y, float c, float s) {
  int cx[kMaxFootprint], cy[kMaxFootprint];
  const int n = P.footprint_size;
  for (int i = 0; i < n; ++i) {
    const float wx = x + (P.fp_x[i] * c - P.fp_y[i] * s);
    const float wy = y + (P.fp_x[i] * s + P.fp_y[i] * c);
    const float fx = (wx - m.origin_x) * m.inv_resolution;
    const float fy = (wy - m.origin_y) * m.inv_resolution;
    if (!(fx >= 0.f && fy >= 0.f && fx < static_cast<float>(m.nx) && fy < static_cast<float>(m.ny)))
      return costmap2d::LETHAL_OBSTACLE;
    cx[i] = static_cast<int>(fx);
    cy[i] = static_cast<int>(fy);
    if (cx[i] >= m.nx) cx[i] = m.nx - 1;
    if (cy[i] >= m.ny) cy[i] = m.ny - 1;
  }
  std::uint8_t best = 0;
  for (int i = 0; i < n; ++i) {
    const int j = i + 1 < n ? i + 1 : 0;
    int x0 = cx[i], y0 = cy[i];
    const int x1 = cx[j], y1 = cy[j];
    const int dx = x1 > x0 ? x1 - x0 : x0 - x1, dy = y1 > y0 ? y1 - y0 : y0 - y1;
    const int sx = x1 >= x0 ? 1 : -1, sy = y1 >= y0 ? 1 : -1;
    int err = dx - dy;
    while (true) {
      const std::uint8_t v = m.cells[y0 * m.nx + x0];
      if (v == costmap2d::LETHAL_OBSTACLE) return v;
      if (v > best) best = v;
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 > -dy) {
        err -= dy;
        x0 += sx;
      }
      if (e2 < dx) {
        err += dx;
        y0 += sy;
      }
    }
  }
  return best;
}

/// One pose (Nav2's costAtPose and inCollision): true for a collision, else
/// its raw term in *a. The cell under the pose (NO_INFORMATION off the map);
/// with consider_footprint, where that value reaches the circumscribed cost,
/// the footprint's cost decides the collision; the term is read from the
/// footprint's value (ObstaclesCritic) or the centre's (CostCritic). A free
/// centre is skipped by CostCritic before any footprint check. `term0`,
/// `term1`: tables.term[0] and [1] flattened ([g * 256 + value]).
MPPI_OBS_HD bool eval_pose(const costmap2d::DeviceCostmapView& m, const ObstacleParams& P, const float* term0,
                           const float* term1, float x, float y, float yaw, int g, float* a) {
  const float fx = (x - m.origin_x) * m.inv_resolution;
  const float fy = (y - m.origin_y) * m.inv_resolution;
  const bool on = fx >= 0.f && fy >= 0.f && fx < static_cast<float>(m.nx) && fy < static_cast<float>(m.ny);
  const int c = on ? costmap2d::cost_at(m, x, y) : costmap2d::NO_INFORMATION;
  *a = 0.f;
  if (P.kind == kCostCritic && c == 0) return false;
  int v = c, using_fp = 0;
  if (P.consider_footprint && P.footprint_size >= 3 && on &&
      (static_cast<float>(c) >= P.possible_collision_cost || P.possible_collision_cost < 1.f)) {
    float s, co;
    ground::sincos(yaw, &s, &co);
    v = footprint_cost(m, P, x, y, co, s);
    using_fp = 1;
  }
  if (P.tables.collide[using_fp][v]) return true;
  *a = P.kind == kCostCritic ? term0[g * 256 + c] : (using_fp ? term1 : term0)[g * 256 + v];
  return false;
}

/// Whether the rollout's first pose is within near_goal_distance of the goal.
MPPI_OBS_HD bool near_goal(const ObstacleParams& P, float x, float y) {
  const float dx = x - P.gx, dy = y - P.gy;
  return dx * dx + dy * dy < P.near_goal_distance * P.near_goal_distance;
}

/// a^(p-1) for p >= 1 (the factor from raw step terms to per-step costs).
MPPI_OBS_HD float power_factor(int power, float total) {
  float f = 1.f;
  for (int i = 1; i < power; ++i) f = f * total;
  return f;
}

}  // namespace mppi::obstacles
