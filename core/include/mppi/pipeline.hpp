// mppi/pipeline.hpp - build a whole pipeline (plugins, grids, optimizer) from
// a PipelineConfig and a Registry. Used by mppi_run, mppi_sim and mppi_bench.
//
// build_pipeline() does, in this order, stopping at the first problem with
// one line in *error (the instance's key path, the plugin and the cause):
//   1. create every plugin through the registry (the kind is checked there);
//   2. declare its parameters and apply the YAML namespace (apply_parameters);
//   3. init in order: dynamics (then its pose layout, Dynamics::bind_pose_layout(),
//      and controller.failsafe against its failsafe modes); reference (ctx.map:
//      the controller's grid, filled later; ctx.mission); world (then
//      MapSource::initialize into world_grid); map (ctx.world = world grid,
//      initialize into map_grid); sampler; smoother; costs (ctx.map = map
//      grid, else world grid); transport (ctx.world, ctx.geometry from the
//      world source, ctx.mission). After the reference, ctx.reference_extensions
//      names the provider's extension values and ctx.reference is its initial
//      Reference. Decorators of the transport and map roles are made after the
//      instance they wrap, innermost first, each given the one inside.
//   4. the Optimizer (Optimizer::create).
// With only `map:` given, it serves as the world (no separate map grid).
// The seed every plugin and the optimizer see is controller.seed + seed_offset.
// Destruction: the optimizer first, then the transport, costs, smoother,
// sampler, map sources, dynamics, and the grids last.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mppi/config.hpp"
#include "mppi/map_source.hpp"
#include "mppi/optimizer.hpp"
#include "mppi/reference.hpp"
#include "mppi/registry.hpp"
#include "mppi/runtime_parameters.hpp"
#include "mppi/transport.hpp"
#include "mppi/voxel_grid.hpp"

namespace mppi {

struct BuildOptions {
  bool with_transport = true;    ///< create and init the transport (mppi_bench: false)
  bool with_optimizer = true;    ///< create the Optimizer
  std::string output_dir;        ///< InitContext::output_dir
  std::uint64_t seed_offset = 0; ///< added to controller.seed (trial index)
};

struct LoadedPipeline {
  PipelineConfig config;                 ///< as given (seed offset applied to controller.seed)
  std::unique_ptr<VoxelGrid> world_grid; ///< null without world/map sources
  std::unique_ptr<VoxelGrid> map_grid;   ///< null unless both world and map are given
  std::shared_ptr<Dynamics> dynamics;
  std::shared_ptr<MapSource> world;      ///< may be null
  std::shared_ptr<MapSource> map;        ///< may be null (then the world grid is the map)
  std::shared_ptr<Sampler> sampler;
  std::shared_ptr<Smoother> smoother;    ///< may be null (plugin `none` is a real object)
  std::shared_ptr<Parameterization> parameterization;  ///< null without a `parameterization:` section
  std::vector<WeightedCost> costs;
  std::shared_ptr<ReferenceProvider> reference;  ///< null without a mission or a `reference:` section
  std::shared_ptr<Transport> transport;  ///< null when not requested (the outermost decorator, if any)
  /// controller.failsafe resolved against the dynamics: kFailsafeStop, kFailsafeNominal, or an
  /// index into Dynamics::failsafe_modes().
  int failsafe_mode = -1;
  static constexpr int kFailsafeNominal = -1;
  static constexpr int kFailsafeStop = -2;
  const WorldGeometry* geometry = nullptr;  ///< from the world source, may be null
  std::unique_ptr<Optimizer> optimizer;  ///< null when not requested
  /// Every plugin parameter by name; dynamic ones can be changed (set()).
  RuntimeParameters parameters;

  /// The controller's map: map_grid, else world_grid, else null.
  VoxelGrid* controller_map() const { return map_grid ? map_grid.get() : world_grid.get(); }
  /// The plugins as the Optimizer takes them.
  PipelinePlugins plugins() const;

  LoadedPipeline() = default;
  LoadedPipeline(const LoadedPipeline&) = delete;
  LoadedPipeline& operator=(const LoadedPipeline&) = delete;
  ~LoadedPipeline();
};

/// Returns null with one line in *error on failure. Never throws.
std::unique_ptr<LoadedPipeline> build_pipeline(const PipelineConfig& config, const Registry& registry,
                                               const BuildOptions& options, Logger* logger,
                                               std::string* error);

}  // namespace mppi
