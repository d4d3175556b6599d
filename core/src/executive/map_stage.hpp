// map_stage.hpp - the controller's map in the cycle: the `map` source's
// update at the estimate, then Optimizer::map_changed() once for every change
// of the grid, whoever made it (the map source, a transport applying a
// received map cloud, ...). Internal to mppi_core.
#pragma once

#include <cstdint>

#include "mppi/dynamics.hpp"
#include "mppi/map_source.hpp"
#include "mppi/optimizer.hpp"
#include "../map_watch.hpp"

namespace mppi {

class MapStage {
 public:
  MapStage(MapSource* source, VoxelGrid* grid, const VoxelGrid* controller_map)
      : source_(source), grid_(grid), watch_(controller_map) {}

  void update(double elapsed, const float* x, const Pose& pose, const Reference& ref, Optimizer& opt) {
    if (source_ && grid_) {
      MapUpdateInput in;
      in.time = elapsed;
      in.state = x;
      in.position = pose.position;
      in.yaw = pose.yaw();
      in.reference = &ref;
      source_->update(in, *grid_);
    }
    watch_.sync(opt);
  }
  std::uint64_t notifications() const { return watch_.notifications(); }

 private:
  MapSource* source_;
  VoxelGrid* grid_;
  MapWatch watch_;
};

}  // namespace mppi
