// occupancy.cpp - VoxelGrid (nz == 1) -> Costmap2D, full or from the grid's changes.
#include "mppi/costmap2d/occupancy.hpp"

#include <algorithm>
#include <sstream>

namespace mppi {
namespace costmap2d {

bool parse_unknown_policy(const std::string& w, UnknownPolicy* out) {
  if (w == "free") *out = UnknownPolicy::kFree;
  else if (w == "unknown") *out = UnknownPolicy::kUnknown;
  else if (w == "lethal") *out = UnknownPolicy::kLethal;
  else return false;
  return true;
}

const char* to_string(UnknownPolicy p) {
  switch (p) {
    case UnknownPolicy::kFree: return "free";
    case UnknownPolicy::kUnknown: return "unknown";
    case UnknownPolicy::kLethal: return "lethal";
  }
  return "?";
}

void OccupancyMirror::reset(const VoxelGrid& grid, std::size_t max_windows) {
  cells_.assign(grid.data(), grid.data() + grid.cell_count());
  version_ = grid.version();
  windows_.clear();
  windows_.reserve(std::max<std::size_t>(max_windows, 1));
}

void OccupancyMirror::clear() {
  cells_.clear();
  windows_.clear();
  version_ = 0;
}

std::uint8_t occupancy_to_cost(Cell c, UnknownPolicy unknown) {
  switch (c) {
    case Cell::kOccupied: return LETHAL_OBSTACLE;
    case Cell::kFree: return FREE_SPACE;
    case Cell::kUnknown: break;
  }
  switch (unknown) {
    case UnknownPolicy::kFree: return FREE_SPACE;
    case UnknownPolicy::kLethal: return LETHAL_OBSTACLE;
    case UnknownPolicy::kUnknown: break;
  }
  return NO_INFORMATION;
}

bool OccupancyConverter::check(const VoxelGrid& grid, CostmapGeometry* g, std::string* error) const {
  const GridGeometry& gg = grid.geometry();
  std::ostringstream os;
  if (gg.size[2] != 1) {
    os << "occupancy grid has " << gg.size[2]
       << " layers: a ground costmap needs nz == 1 (one layer in z)";
  } else if (gg.resolution[0] != gg.resolution[1]) {
    os << "occupancy grid resolution " << gg.resolution[0] << " m in x and " << gg.resolution[1]
       << " m in y: a costmap has square cells; use equal x and y resolutions";
  } else {
    g->nx = gg.size[0];
    g->ny = gg.size[1];
    g->resolution = gg.resolution[0];
    g->origin_x = gg.origin[0];
    g->origin_y = gg.origin[1];
    std::string why;
    if (g->IsValid(&why)) return true;
    os << "occupancy grid: " << why;
  }
  if (error) *error = os.str();
  return false;
}

bool OccupancyConverter::rebuild(const VoxelGrid& grid, Costmap2D* out, std::string* error) {
  CostmapGeometry g;
  if (!check(grid, &g, error)) return false;
  if (out->geometry() != g || out->cell_count() != grid.cell_count()) out->reset(g, FREE_SPACE);
  out->set_outside(occupancy_to_cost(grid.outside(), opt_.unknown));
  const std::int8_t* s = grid.data();
  std::uint8_t* d = out->mutable_data();
  const std::size_t n = grid.cell_count();
  for (std::size_t i = 0; i < n; ++i) d[i] = occupancy_to_cost(static_cast<Cell>(s[i]), opt_.unknown);
  out->mark_all_dirty();
  synced_ = true;
  synced_map_ = out;
  return true;
}

bool OccupancyConverter::refresh(const VoxelGrid& grid, Costmap2D* out, std::string* error) {
  CostmapGeometry g;
  if (!check(grid, &g, error)) return false;
  if (!synced_ || synced_map_ != out || grid.all_dirty() || out->geometry() != g ||
      out->cell_count() != grid.cell_count())
    return rebuild(grid, out, error);
  out->set_outside(occupancy_to_cost(grid.outside(), opt_.unknown));
  const std::int8_t* s = grid.data();
  std::uint8_t* d = out->mutable_data();
  const std::size_t nx = static_cast<std::size_t>(g.nx);
  for (const VoxelGrid::Range& r : grid.changes()) {
    // A linear range spans whole rows in the middle: record row by row.
    std::size_t i = r.first;
    while (i <= r.last) {
      const std::size_t row = i / nx, row_end = std::min(r.last, row * nx + nx - 1);
      bool changed = false;
      for (std::size_t j = i; j <= row_end; ++j) {
        const std::uint8_t v = occupancy_to_cost(static_cast<Cell>(s[j]), opt_.unknown);
        if (d[j] != v) {
          d[j] = v;
          changed = true;
        }
      }
      if (changed)
        out->mark_dirty({static_cast<int>(i - row * nx), static_cast<int>(row),
                         static_cast<int>(row_end - row * nx + 1), static_cast<int>(row + 1)});
      i = row_end + 1;
    }
  }
  return true;
}

}  // namespace costmap2d
}  // namespace mppi
