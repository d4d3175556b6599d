// mppi/costmap2d/occupancy.hpp - a costmap from the core's occupancy grid.
//
// Ground maps are VoxelGrids with nz == 1: cell (ix, iy, 0) becomes costmap
// cell (ix, iy) with the same resolution (equal in x and y) and origin.
// occupied -> LETHAL_OBSTACLE, free -> FREE_SPACE, unknown -> per UnknownPolicy.
// The grid's outside value maps the same way to the costmap's outside value.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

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

/// A plugin's own copy of a one-layer occupancy grid that finds what changed
/// by comparison (row by row, only when VoxelGrid::version() moved), so it
/// does not depend on who clears the grid's change list (the core's device
/// upload does, once per cycle). Allocates only in reset().
class OccupancyMirror {
 public:
  /// Copies `grid`'s cells and version; reserves room for `max_windows`
  /// changed windows per sync().
  void reset(const VoxelGrid& grid, std::size_t max_windows = Costmap2D::kMaxDirtyWindows);
  /// Forgets the grid (cells() empty; sync() then does nothing).
  void clear();
  /// The copy, index (iy * nx + ix) as in the grid.
  const std::vector<std::int8_t>& cells() const { return cells_; }

  /// Brings the copy up to date with `grid` (the grid given to reset(): same
  /// cell count, else nothing happens). In each changed row the span from its
  /// first to its last changed cell is copied and `on_cell(i)` is called for
  /// every cell of it, with its linear index (cells()[i] already holds the new
  /// value; cells inside the span may be unchanged). Returns the changed area as windows of whole runs of changed
  /// rows (each the union of its rows' changed x ranges; past the reserved
  /// count the last window absorbs the rest); empty when nothing changed.
  /// Never allocates.
  template <class OnCell>
  const std::vector<Window>& sync(const VoxelGrid& grid, OnCell&& on_cell) {
    windows_.clear();
    if (grid.version() == version_) return windows_;
    version_ = grid.version();
    if (grid.cell_count() != cells_.size() || cells_.empty()) return windows_;
    const int nx = grid.nx(), ny = grid.ny();
    const std::int8_t* src = grid.data();
    Window run;  // consecutive changed rows
    for (int iy = 0; iy < ny; ++iy) {
      const std::size_t row = static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx);
      if (std::memcmp(src + row, cells_.data() + row, static_cast<std::size_t>(nx)) == 0) {
        add(&run);
        continue;
      }
      int x0 = 0, x1 = nx - 1;
      while (src[row + x0] == cells_[row + x0]) ++x0;
      while (src[row + x1] == cells_[row + x1]) --x1;
      for (int ix = x0; ix <= x1; ++ix) {
        cells_[row + ix] = src[row + ix];
        on_cell(row + static_cast<std::size_t>(ix));
      }
      const Window w{x0, iy, x1 + 1, iy + 1};
      run = run.empty() ? w : run.united(w);
    }
    add(&run);
    return windows_;
  }

 private:
  /// Appends a finished run (the last window absorbs it when the list is full).
  void add(Window* run) {
    if (run->empty()) return;
    if (windows_.size() == windows_.capacity())
      windows_.back() = windows_.back().united(*run);
    else
      windows_.push_back(*run);
    *run = Window{};
  }
  std::vector<std::int8_t> cells_;
  std::uint64_t version_ = 0;
  std::vector<Window> windows_;
};

}  // namespace costmap2d
}  // namespace mppi
