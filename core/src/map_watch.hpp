// map_watch.hpp - tells the optimizer about every change of the controller's
// map, whoever made it (a map source's update(), a transport applying a
// received map cloud in latest_state(), anything else holding the grid).
// Internal to mppi_core (used by the executive; tests include core/src).
#pragma once

#include <cstdint>

#include "mppi/optimizer.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {

class MapWatch {
 public:
  /// Starts from the grid's current version (what the optimizer saw at create()).
  explicit MapWatch(const VoxelGrid* grid = nullptr) { reset(grid); }
  void reset(const VoxelGrid* grid) {
    grid_ = grid;
    seen_ = grid ? grid->version() : 0;
  }
  /// Call right before Optimizer::iterate(): if the grid's version differs
  /// from the last one seen, calls opt.map_changed() once and remembers the
  /// version. Returns whether it notified. No allocation, no locking.
  bool sync(Optimizer& opt) {
    if (!grid_) return false;
    const std::uint64_t v = grid_->version();
    if (v == seen_) return false;
    seen_ = v;
    ++notifications_;
    opt.map_changed();
    return true;
  }
  std::uint64_t seen_version() const { return seen_; }
  std::uint64_t notifications() const { return notifications_; }

 private:
  const VoxelGrid* grid_ = nullptr;
  std::uint64_t seen_ = 0;
  std::uint64_t notifications_ = 0;
};

}  // namespace mppi
