// VoxelPlanner: a path through a 3D occupancy grid (mppi/voxel_grid.hpp) for
// the `guidance` reference provider, on libs/gridsearch's BestFirstSearch.
//
// prepare() takes a snapshot of the map and builds the planning field (also in
// slices: prepare_begin(), then prepare_step() with a work budget): a cell
// is blocked when it is occupied, when its centre lies closer than
// `clearance` to an occupied cell's centre, when its centre is outside the
// altitude band [z_min, z_max] (grids with more than one layer), or, with
// unknown = forbidden, when it is unknown. Other cells cost
//   c = proximity + (unknown cell and unknown = costly ? unknown_cost : 0),
//   proximity = ((inflation_radius - d) / (inflation_radius - clearance))^2 for d < inflation_radius,
// d being the distance to the nearest occupied centre. A move between two
// cells (26 neighbours; a diagonal move also needs the cells it passes
// beside to be open) costs length [m] * (1 + cost_penalty * mean(c)), the
// mean over the cells the straight segment visits (voxel traversal). The
// heuristic is the straight-line length. A* (its path then shortened where a
// straight move between two of its cells costs no more than the path between
// them) or Theta* (any-angle, more line-of-sight checks per expansion).
// A search is begun from a start and goal point and run in slices of
// expansions (step()), so a caller can spread it over control cycles; the
// field stays the snapshot's until the next prepare(). Buffers are sized on
// the first prepare() of a geometry; nothing allocates afterwards except the
// failure reasons.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/gridsearch/best_first.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi::guidance {

enum class UnknownSpace { kFree, kCostly, kForbidden };
/// "free" | "costly" | "forbidden"; false otherwise.
bool parse_unknown_space(const std::string& w, UnknownSpace* out);
const char* unknown_space_name(UnknownSpace u);

struct VoxelPlannerParams {
  gridsearch::Mode mode = gridsearch::Mode::kAStar;
  /// A*: shortcut the path where a straight move costs no more (line of sight on the field).
  bool smooth = true;
  UnknownSpace unknown = UnknownSpace::kCostly;
  double unknown_cost = 0.5;      ///< added to an unknown cell's cost (costly), >= 0
  double cost_penalty = 2.0;      ///< weight of the cell costs in a move's cost, >= 0
  double clearance = 0.5;         ///< [m] cells nearer an occupied centre are blocked, >= 0
  double inflation_radius = 1.5;  ///< [m] proximity cost up to this distance, >= clearance
  double z_min = 0.5, z_max = 8.0;  ///< [m] altitude band of the path (grids with several layers)
  std::size_t max_expansions = 200000;  ///< budget of one search, > 0
  double snap_radius = 1.5;       ///< [m] a blocked start or goal moves to the nearest open cell this close
  /// One line on failure.
  bool validate(std::string* error) const;
};

class VoxelPlanner {
 public:
  void set_params(const VoxelPlannerParams& p) { p_ = p; }
  const VoxelPlannerParams& params() const { return p_; }

  /// Snapshot of `map` and the planning field (see above): prepare_begin() and
  /// prepare_step() until it returns true.
  void prepare(const VoxelGrid& map);
  /// Takes the snapshot (a copy of the cells); the field is built by prepare_step().
  void prepare_begin(const VoxelGrid& map);
  /// Builds at most about `work` cell updates of the field (0: all); true once it is ready.
  bool prepare_step(std::size_t work);
  bool prepared() const { return phase_ == Phase::kReady; }
  /// Starts a search; false with a one-line reason when the start or goal is
  /// off the map, or the goal is inside an obstacle (known occupied, or
  /// blocked with no open cell within snap_radius), or the start has no open
  /// cell within snap_radius. `goal_unreachable` (may be null) is set true
  /// when that failure means the goal itself cannot be reached.
  bool begin(const std::array<double, 3>& start, const std::array<double, 3>& goal, std::string* why,
             bool* goal_unreachable = nullptr);
  /// Expands at most `slice` nodes (0: up to the budget).
  gridsearch::Status step(std::size_t slice);
  gridsearch::Status status() const { return search_.status(); }
  std::size_t expansions() const { return search_.expansions(); }
  /// After kFound: start point, the path's cell centres, goal point.
  void path(std::vector<std::array<double, 3>>* out);
  /// The snapped cells' centres of the current search.
  const std::array<double, 3>& start_point() const { return start_; }
  const std::array<double, 3>& goal_point() const { return goal_; }

  /// True when the straight segment a -> b passes through a cell of the
  /// snapshot's field that is blocked (tests and path checks).
  bool segment_blocked(const std::array<double, 3>& a, const std::array<double, 3>& b) const;
  /// The field value of the cell holding p: < 0 blocked (or off the map).
  float field_at(const std::array<double, 3>& p) const;
  const GridGeometry& geometry() const { return grid_.geometry(); }

  // The graph interface of gridsearch::BestFirstSearch.
  int successor_count() const { return 26; }
  int successor(int s, int k) const;
  double move_cost(int s, int k, int n) const;
  double heuristic(int n) const;
  double straight_length(int a, int b) const;
  double line_cost(int a, int b) const;

 private:
  void cell_of(int n, int* x, int* y, int* z) const;
  std::array<double, 3> centre(int n) const;
  bool snap(int* ix, int* iy, int* iz) const;

  VoxelPlannerParams p_;
  VoxelGrid grid_;                    ///< the snapshot
  std::vector<float> dist_, field_;   ///< distance to the nearest occupied centre; field value
  struct Offset { int dx, dy, dz; float d; };
  std::vector<Offset> kernel_;        ///< offsets within inflation_radius
  GridGeometry kernel_geom_;
  double kernel_radius_ = -1.0;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::array<double, 3> res_{1, 1, 1};
  int dn_[26] = {};
  int dxyz_[26][3] = {};
  double len_[26] = {};
  int goal_node_ = 0;
  std::array<double, 3> start_{}, goal_{}, start_in_{}, goal_in_{};
  gridsearch::BestFirstSearch search_;
  std::vector<int> cells_;
  enum class Phase { kIdle, kDistances, kField, kReady };
  Phase phase_ = Phase::kIdle;
  std::size_t cursor_ = 0;
};

}  // namespace mppi::guidance
