// mppi/costmap2d/occupancy.hpp - a costmap from the core's occupancy grid.
//
// Ground maps are VoxelGrids with nz == 1: cell (ix, iy, 0) becomes costmap
// cell (ix, iy) with the same resolution (equal in x and y) and origin.
// occupied -> LETHAL_OBSTACLE, free -> FREE_SPACE, unknown -> per UnknownPolicy.
// The grid's outside value maps the same way to the costmap's outside value.
#pragma once

#include <string>

#include "mppi/costmap2d/costmap2d.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace costmap2d {

enum class UnknownPolicy { kFree, kUnknown, kLethal };

/// "free" | "unknown" | "lethal" -> policy; false for any other word.
bool parse_unknown_policy(const std::string& word, UnknownPolicy* out);
const char* to_string(UnknownPolicy p);

struct OccupancyOptions {
  UnknownPolicy unknown = UnknownPolicy::kUnknown;
};

/// Costmap value of one occupancy cell.
std::uint8_t occupancy_to_cost(Cell c, UnknownPolicy unknown);

class OccupancyConverter {
 public:
  explicit OccupancyConverter(const OccupancyOptions& o = {}) : opt_(o) {}
  const OccupancyOptions& options() const { return opt_; }

  /// Brings *out up to date with `grid`: in place from grid.changes() when the
  /// geometry matches and a previous refresh() saw this grid's state (the
  /// grid's changes are then those since the caller's last clear_changes());
  /// otherwise a full rebuild. Changed cells are recorded dirty in *out; the
  /// grid's changes are left for the caller to clear. Errors (nz != 1, x and y
  /// resolutions differ) are one line: false and *out unchanged.
  bool refresh(const VoxelGrid& grid, Costmap2D* out, std::string* error);
  /// Full rebuild whatever the grid's changes say.
  bool rebuild(const VoxelGrid& grid, Costmap2D* out, std::string* error);
  /// Forget what refresh() has seen (the next refresh() rebuilds).
  void invalidate() { synced_ = false; }

 private:
  bool check(const VoxelGrid& grid, CostmapGeometry* g, std::string* error) const;
  OccupancyOptions opt_;
  bool synced_ = false;
  const Costmap2D* synced_map_ = nullptr;
};

}  // namespace costmap2d
}  // namespace mppi
