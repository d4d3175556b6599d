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
struct ObstacleParams {
  std::int32_t ix = 0, iy = 1, iyaw = -1;  ///< pose elements of the state
  std::int32_t power = 1;                  ///< cost_power
  std::int32_t consider_footprint = 0;
  std::int32_t footprint_size = 0;         ///< vertices in fp_x / fp_y
  float fp_x[kMaxFootprint] = {};          ///< footprint, robot frame [m]
  float fp_y[kMaxFootprint] = {};
  /// Point costs at or above this are checked with the footprint (Nav2's
  /// circumscribed cost; <= 0: always).
  float possible_collision_cost = 0.f;
  float collision_score = 0.f;             ///< critical_weight * collision_cost
  // near-goal state: decided on the host (gate 1, `near` holds it) or per
  // rollout from its first predicted pose (gate 2)
  std::int32_t gate = 1;
  std::int32_t near = 0;
  float gx = 0.f, gy = 0.f;                ///< the goal
  float near_goal_distance = 0.f;          ///< [m]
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

/// The cell value scored for a pose and whether it came from the footprint
/// (Nav2's costAtPose: off the map NO_INFORMATION; the footprint only where
/// the point cost reaches the circumscribed cost).
MPPI_OBS_HD int pose_cost(const costmap2d::DeviceCostmapView& m, const ObstacleParams& P, float x, float y, float c,
                          float s, int* using_footprint) {
  const std::uint8_t v = costmap2d::cost_at(m, x, y);
  *using_footprint = 0;
  const float fx = (x - m.origin_x) * m.inv_resolution;
  const float fy = (y - m.origin_y) * m.inv_resolution;
  const bool on_map = fx >= 0.f && fy >= 0.f && fx < static_cast<float>(m.nx) && fy < static_cast<float>(m.ny);
  if (!on_map) return costmap2d::NO_INFORMATION;
  if (P.consider_footprint && P.footprint_size >= 3 &&
      (static_cast<float>(v) >= P.possible_collision_cost || P.possible_collision_cost < 1.f)) {
    *using_footprint = 1;
    return footprint_cost(m, P, x, y, c, s);
  }
  return v;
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
