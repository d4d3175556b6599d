// Hybrid-A* for car-like robots (the `hybrid_astar` algorithm of the
// `global_planner` reference provider; docs/ground.md, "Global planner").
//
// The search runs over (cell, heading bin) nodes that each carry a continuous
// pose (x, y, yaw). A node expands by six motion primitives: forward and, with
// allow_reverse, backward arcs of the minimum turning radius to the left and to
// the right, and straight moves, all of one arc length (the shortest arc that
// turns a whole number of heading bins and leaves the cell: its chord is at
// least sqrt(2) cells). A primitive is rejected when a point of it (sampled at
// half a cell) lies on a cell at or above lethal_cost, or an unknown cell the
// policy forbids. The cost of a move is its length times
// (1 + cost_penalty cost / 252), times non_straight_penalty for an arc and
// reverse_penalty backwards, plus change_penalty [m] where the direction of
// travel flips (Nav2 Smac Hybrid-A*'s penalties). The heuristic is the larger
// of the straight-line distance and the obstacle-aware grid distance to the
// goal (an 8-connected Dijkstra from the goal cell, once per plan). A node
// within goal_xy_tolerance of the goal and, for a goal with a heading, within
// goal_yaw_tolerance of its heading ends the search.
//
// The path: the start pose, then every primitive in poses about one cell apart
// (so that path poses are spaced as on a grid path), the last one moved onto the
// goal, each with the robot's heading (backwards moves keep the heading, so a reverse
// segment's poses face away from its direction of travel) and the direction of
// the move that reaches it. All buffers are sized by reserve() (or on the
// first plan) and reused; a plan allocates nothing once they have grown.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/costmap2d/costmap2d.hpp"

namespace mppi::plugins {

struct HybridParams {
  double min_turning_radius = 0.8;  ///< [m]
  bool allow_reverse = true;
  int heading_bins = 72;
  double reverse_penalty = 2.0;       ///< multiplies the cost of a backwards move (>= 1)
  double change_penalty = 1.0;        ///< [m] added where the direction of travel flips
  double non_straight_penalty = 1.05;  ///< multiplies the cost of an arc (>= 1)
  double cost_penalty = 3.0;
  int lethal_cost = 253;
  bool unknown_blocks = true;
  double goal_xy_tolerance = 0.15;   ///< [m]
  double goal_yaw_tolerance = 0.15;  ///< [rad]
  std::size_t max_expansions = 200000;
  /// [m] A start in the inscribed zone (cost >= lethal_cost, below LETHAL_OBSTACLE) may
  /// move through such cells within this distance of it, to leave the zone.
  double escape_radius = 0.5;
};

struct HybridPose {
  double x = 0.0, y = 0.0, yaw = 0.0;
  int direction = 1;  ///< +1 forwards, -1 backwards: the move that reaches this pose (the start: its first move)
};

class HybridAStar {
 public:
  void set_params(const HybridParams& p) { p_ = p; }
  const HybridParams& params() const { return p_; }
  /// Plans from (sx, sy, syaw) to (gx, gy[, gyaw]) on `map`. On success fills `path`
  /// (start first, goal last) and returns true; otherwise writes the reason to `why`.
  bool plan(const costmap2d::Costmap2D& map, double sx, double sy, double syaw, double gx, double gy, double gyaw,
            bool goal_has_yaw, std::vector<HybridPose>* path, std::string* why);
  std::size_t last_expansions() const { return expansions_; }
  /// The arc length of one primitive on the last map [m].
  double step_length() const { return step_; }

 private:
  struct Node {
    double x, y, yaw, g;
    int parent;     ///< node index, -1 for the start
    std::int8_t dir;
    std::int8_t steer;   ///< -1, 0, 1: the primitive that reaches this node
    std::uint8_t state;  ///< 0 new, 1 open, 2 closed
  };
  bool blocked(const costmap2d::Costmap2D& map, double x, double y, double* cost) const;
  double sx_ = 0.0, sy_ = 0.0;  ///< the start of the plan
  bool escape_ = false;         ///< the start lies in the inscribed zone
  void grid_heuristic(const costmap2d::Costmap2D& map, int gix, int giy);

  HybridParams p_;
  std::vector<Node> nodes_;                        ///< one per (cell, bin)
  std::vector<std::uint32_t> touched_;             ///< node indices to reset before the next plan
  std::vector<std::pair<double, std::uint32_t>> heap_;
  std::vector<float> h2d_;                          ///< grid distance to the goal per cell [m]
  std::vector<std::pair<float, std::uint32_t>> dheap_;
  std::size_t expansions_ = 0;
  double step_ = 0.0;
};

}  // namespace mppi::plugins
