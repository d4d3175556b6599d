// mppi/costmap2d/planner.hpp - a global planner on an (inflated) costmap:
// A* on the 8-connected grid of cell centres, or Theta* (any-angle: a node's
// parent may be any earlier node in line of sight).
//
// Cost model (the same for both): a straight move between two cell centres
// costs   length [m] * (1 + cost_penalty * mean(c) / 252)
// where the mean is over the cells the segment touches (a supercover: a move
// through a cell corner touches the cells on both sides), and c is the cell's
// value (unknown cells per `unknown`). A move touching a blocked cell is not
// allowed: values >= lethal_cost (other than NO_INFORMATION) and, with
// unknown = forbidden, NO_INFORMATION. So no move cuts an obstacle's corner.
// A* with the octile heuristic returns a minimum-cost path on the grid;
// Theta*'s paths are any-angle and usually shorter, not necessarily optimal.
//
// The search itself is libs/gridsearch's BestFirstSearch (shared with the 3D
// guidance planner); this class is the 2D grid graph over it. Buffers are
// sized to the map on the first plan() and reused: a replan on a map of the
// same size allocates nothing (except growing `path`).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/gridsearch/best_first.hpp"

namespace mppi {
namespace costmap2d {

enum class PlannerAlgorithm { kAStar, kThetaStar };
enum class UnknownSpace { kFree, kCostly, kForbidden };

/// "astar" | "theta_star"; "free" | "costly" | "forbidden". False otherwise.
bool parse_planner_algorithm(const std::string& w, PlannerAlgorithm* out);
bool parse_unknown_space(const std::string& w, UnknownSpace* out);

struct PlannerParams {
  PlannerAlgorithm algorithm = PlannerAlgorithm::kAStar;
  /// Weight of the cell values in the traversal cost (0: shortest path), >= 0.
  double cost_penalty = 3.0;
  /// Cells with a value >= this (255 aside) are obstacles, in [1, 254].
  /// 253 (default): the robot's centre stays out of the inscribed zone.
  int lethal_cost = INSCRIBED_INFLATED_OBSTACLE;
  UnknownSpace unknown = UnknownSpace::kForbidden;
  /// Value an unknown cell counts as when unknown = costly, in [0, 252].
  int unknown_cost = 200;
  /// Most nodes expanded per plan, >= 0 (0: no limit beyond the cell count).
  std::int64_t max_expansions = 0;
  bool validate(std::string* error) const;
};

struct Pose2 {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

class GridPlanner {
 public:
  /// Throws std::invalid_argument with validate()'s reason.
  explicit GridPlanner(const PlannerParams& p = {});
  void set_params(const PlannerParams& p);
  const PlannerParams& params() const { return p_; }

  /// Plans from (sx, sy) to (gx, gy) [m, world]. On success `path` holds the
  /// start point, the cell centres of the path's nodes in between and the goal
  /// point, each with yaw along the path (the last takes the last segment's).
  /// On failure false, `path` cleared and a one-line reason: start or goal off
  /// the map, in an obstacle, goal unreachable, expansion budget exhausted.
  bool plan(const Costmap2D& map, double sx, double sy, double gx, double gy,
            std::vector<Pose2>* path, std::string* error);

  /// Cost (model above, between cell centres) of the last successful plan.
  double last_cost() const { return last_cost_; }
  std::size_t last_expansions() const { return last_expansions_; }
  /// Cells of the last path (start to goal), map indices.
  const std::vector<int>& last_cells() const { return cells_; }

  /// Cost of the straight move between the centres of cells a and b (map
  /// indices), or a negative value if it touches a blocked cell. Public for
  /// tests and for smoothing a path with the planner's model.
  double segment_cost(const Costmap2D& map, int a, int b) const;

 private:
  struct Graph;
  PlannerParams p_;
  float lut_[256];  // per cell value: cost used in the mean, negative: blocked
  double res_ = 1.0;
  gridsearch::BestFirstSearch search_;
  std::vector<int> cells_;
  double last_cost_ = 0.0;
  std::size_t last_expansions_ = 0;
};

}  // namespace costmap2d
}  // namespace mppi
