// map_common.hpp - small helpers shared by the map source plugins.
#pragma once

#include <string>

#include <fmt/format.h>

#include "mppi/plugin.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {
namespace maps {

/// Choices of the `outside` parameter every map source declares.
inline const char* kOutsideDescription =
    "value of points outside the grid: free (the world has nothing beyond the map), unknown or "
    "occupied (treat leaving the map as a collision)";

/// "free" | "unknown" | "occupied" -> Cell.
inline Cell parse_outside(const std::string& s) {
  if (s == "free") return Cell::kFree;
  if (s == "unknown") return Cell::kUnknown;
  if (s == "occupied") return Cell::kOccupied;
  throw PluginError(fmt::format("outside: '{}' is not one of {{free, unknown, occupied}}", s));
}

/// One-line description of a grid's extent, for error messages.
inline std::string extent_text(const GridGeometry& g) {
  return fmt::format("[{:g}, {:g}] x [{:g}, {:g}] x [{:g}, {:g}] m", g.origin[0],
                     g.origin[0] + g.size[0] * g.resolution[0], g.origin[1],
                     g.origin[1] + g.size[1] * g.resolution[1], g.origin[2],
                     g.origin[2] + g.size[2] * g.resolution[2]);
}

}  // namespace maps
}  // namespace mppi
