// mppi/map_source.hpp - where the controller's map comes from.
//
// A map source fills a VoxelGrid. A pipeline has up to two instances:
//  * `world` - the ground truth (e.g. `forest`, a saved grid or an OctoMap
//    file); it may also offer exact geometry for the simulator;
//  * `map`   - what the controller sees, updated every cycle (e.g.
//    `ground_truth` for the fully observable case, `fov_observer` for the
//    partially observable one); it reads InitContext::world.
// When only one is given it serves as both.
#pragma once

#include "mppi/plugin.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {

struct MapUpdateInput {
  double time = 0.0;                  ///< seconds since start
  const float* state = nullptr;       ///< current estimate (dynamics' layout)
  std::array<double, 3> position{0, 0, 0};  ///< vehicle position (from the dynamics)
  double yaw = 0.0;                   ///< heading if known [rad]
  const Reference* reference = nullptr;     ///< current goal and the next one
};

class MapSource : public Plugin {
 public:
  PluginKind kind() const final { return PluginKind::kMapSource; }

  /// Build the initial grid (geometry and cells). Called once after init().
  virtual void initialize(VoxelGrid& grid) = 0;

  /// Called every cycle before sampling; changes cells through grid.set() so
  /// they are tracked. Not hot-path critical, but must not allocate.
  virtual void update(const MapUpdateInput& in, VoxelGrid& grid) { (void)in; (void)grid; }

  /// Exact geometry of the ground truth, if this source has one.
  virtual const WorldGeometry* geometry() const { return nullptr; }
};

}  // namespace mppi
