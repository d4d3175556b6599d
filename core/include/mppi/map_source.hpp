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

#include <memory>
#include <vector>

#include "mppi/plugin.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {

struct MapUpdateInput {
  double time = 0.0;                  ///< seconds since start
  const float* state = nullptr;       ///< current estimate (dynamics' layout)
  std::array<double, 3> position{0, 0, 0};  ///< vehicle position (Dynamics::pose())
  double yaw = 0.0;                   ///< vehicle heading (Dynamics::pose()) [rad]
  const Reference* reference = nullptr;     ///< what the costs track this cycle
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

  /// Per-run figures for summary.json (gathered once, at the end of the run).
  virtual std::vector<Metric> metrics() const { return {}; }

  /// A decorator wraps another map source (`map.decorators` / `world.decorators`
  /// in YAML): non-null here, it receives the inner source, already
  /// initialised, before its own init().
  virtual class MapSourceDecorator* as_decorator() { return nullptr; }
};

/// A map source that forwards to an inner one (fault injection, latency...).
class MapSourceDecorator : public MapSource {
 public:
  MapSourceDecorator* as_decorator() final { return this; }
  void set_inner(std::shared_ptr<MapSource> inner) { inner_ = std::move(inner); }
  MapSource& inner() const { return *inner_; }
  void initialize(VoxelGrid& grid) override { inner_->initialize(grid); }
  void update(const MapUpdateInput& in, VoxelGrid& grid) override { inner_->update(in, grid); }
  const WorldGeometry* geometry() const override { return inner_->geometry(); }
  std::vector<Metric> metrics() const override { return inner_->metrics(); }

 protected:
  std::shared_ptr<MapSource> inner_;
};

}  // namespace mppi
