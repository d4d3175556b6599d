#include "mppi/pipeline.hpp"

#include <exception>

#include <fmt/format.h>

namespace mppi {

LoadedPipeline::~LoadedPipeline() {
  optimizer.reset();
  transport.reset();
  costs.clear();
  smoother.reset();
  sampler.reset();
  map.reset();
  world.reset();
  geometry = nullptr;
  dynamics.reset();
  map_grid.reset();
  world_grid.reset();
}

PipelinePlugins LoadedPipeline::plugins() const {
  PipelinePlugins p;
  p.dynamics = dynamics;
  p.sampler = sampler;
  p.smoother = smoother;
  p.costs = costs;
  p.map = controller_map();
  return p;
}

namespace {

std::string instance_of(const InstanceConfig& inst) {
  if (!inst.key_path.empty()) return inst.key_path;
  return inst.name.empty() ? inst.role : inst.name;
}

std::string where(const InstanceConfig& inst) {
  const std::string m = inst.mark.str();
  return m.empty() ? instance_of(inst) : m + ": " + instance_of(inst);
}

// Create through the registry, check the C++ type, declare and apply parameters.
template <class T>
std::shared_ptr<T> make(const InstanceConfig& inst, PluginKind kind, const Registry& reg, std::string* error) {
  std::string why;
  std::shared_ptr<Plugin> base = reg.create(inst.plugin, kind, &why);
  if (!base) {
    *error = fmt::format("{}: {}", where(inst), why);
    return nullptr;
  }
  std::shared_ptr<T> obj = std::dynamic_pointer_cast<T>(base);
  if (!obj) {
    *error = fmt::format("{}: plugin '{}' does not implement the {} interface", where(inst), inst.plugin,
                         to_string(kind));
    return nullptr;
  }
  ParameterDeclarer decl;
  obj->declare_parameters(decl);
  apply_parameters(inst, decl);  // throws ConfigError with file:line:col
  return obj;
}

}  // namespace

std::unique_ptr<LoadedPipeline> build_pipeline(const PipelineConfig& config, const Registry& registry,
                                               const BuildOptions& options, Logger* logger,
                                               std::string* error) {
  std::string dummy;
  std::string& err = error ? *error : dummy;
  auto lp = std::make_unique<LoadedPipeline>();
  LoadedPipeline& P = *lp;
  P.config = config;
  P.config.controller.seed = config.controller.seed + static_cast<std::int64_t>(options.seed_offset);
  const ControllerSettings& cs = P.config.controller;
  try {
    // 1 + 2: create and configure every plugin.
    P.dynamics = make<Dynamics>(config.dynamics, PluginKind::kDynamics, registry, &err);
    if (!P.dynamics) return nullptr;
    InstanceConfig world_inst = config.world, map_inst = config.map;
    if (!world_inst.present && map_inst.present) {  // a single source serves as both
      world_inst = map_inst;
      map_inst = InstanceConfig{};
    }
    if (world_inst.present) {
      P.world = make<MapSource>(world_inst, PluginKind::kMapSource, registry, &err);
      if (!P.world) return nullptr;
    }
    if (map_inst.present) {
      P.map = make<MapSource>(map_inst, PluginKind::kMapSource, registry, &err);
      if (!P.map) return nullptr;
    }
    P.sampler = make<Sampler>(config.sampler, PluginKind::kSampler, registry, &err);
    if (!P.sampler) return nullptr;
    if (!config.smoother.plugin.empty()) {
      P.smoother = make<Smoother>(config.smoother, PluginKind::kSmoother, registry, &err);
      if (!P.smoother) return nullptr;
    }
    for (const auto& ci : config.costs) {
      auto c = make<Cost>(ci, PluginKind::kCost, registry, &err);
      if (!c) return nullptr;
      P.costs.push_back({c, ci.weight});
    }
    if (options.with_transport && !config.transport.plugin.empty()) {
      P.transport = make<Transport>(config.transport, PluginKind::kTransport, registry, &err);
      if (!P.transport) return nullptr;
    }

    // 3. init in order.
    InitContext base;
    base.backend = (cs.backend == "cuda"
#if defined(MPPI_WITH_CUDA)
                    || cs.backend == "auto"
#endif
                    ) ? Backend::kCuda : Backend::kCpu;
    base.rollouts = cs.rollouts;
    base.horizon = cs.horizon;
    base.dt = cs.dt;
    base.rate_hz = cs.rate;
    base.seed = static_cast<std::uint64_t>(cs.seed);
    base.output_dir = options.output_dir;
    base.config_dir = config.dir;
    base.logger = logger;
    base.mission = config.has_mission ? &P.config.mission : nullptr;  // map sources check goals against it
    auto init = [&](Plugin& p, const InstanceConfig& inst, InitContext ctx) {
      ctx.instance = instance_of(inst);
      std::string why;
      if (!p.init(ctx, &why)) {
        const std::string m = inst.mark.str();
        err = m.empty() ? why : fmt::format("{}: {} (plugin '{}')", m, why, inst.plugin);
        return false;
      }
      return true;
    };

    if (!init(*P.dynamics, config.dynamics, base)) return nullptr;
    base.dynamics = P.dynamics.get();

    auto initialize = [&](MapSource& src, const InstanceConfig& inst, VoxelGrid& grid) {
      try {
        src.initialize(grid);
      } catch (const std::exception& e) {
        err = fmt::format("{}: initialize failed: {}", where(inst), e.what());
        return false;
      }
      std::string why;
      if (!grid.geometry().IsValid(&why)) {
        err = fmt::format("{}: plugin '{}' produced an invalid grid: {}", where(inst), inst.plugin, why);
        return false;
      }
      return true;
    };
    if (P.world) {
      P.world_grid = std::make_unique<VoxelGrid>();
      InitContext ctx = base;
      ctx.map = P.world_grid.get();
      if (!init(*P.world, world_inst, ctx)) return nullptr;
      if (!initialize(*P.world, world_inst, *P.world_grid)) return nullptr;
      P.geometry = P.world->geometry();
    }
    if (P.map) {
      P.map_grid = std::make_unique<VoxelGrid>();
      InitContext ctx = base;
      ctx.world = P.world_grid.get();
      ctx.geometry = P.geometry;
      ctx.map = P.map_grid.get();
      if (!init(*P.map, map_inst, ctx)) return nullptr;
      if (!initialize(*P.map, map_inst, *P.map_grid)) return nullptr;
    }
    VoxelGrid* cmap = P.controller_map();

    if (!init(*P.sampler, config.sampler, base)) return nullptr;
    if (P.smoother && !init(*P.smoother, config.smoother, base)) return nullptr;
    for (std::size_t i = 0; i < P.costs.size(); ++i) {
      InitContext ctx = base;
      ctx.map = cmap;
      ctx.world = P.world_grid.get();
      if (!init(*P.costs[i].cost, config.costs[i], ctx)) return nullptr;
    }
    if (P.transport) {
      InitContext ctx = base;
      ctx.map = cmap;
      ctx.world = P.world_grid.get();
      ctx.geometry = P.geometry;
      ctx.mission = config.has_mission ? &P.config.mission : nullptr;
      if (!init(*P.transport, config.transport, ctx)) return nullptr;
    }

    // 4. the optimizer.
    if (options.with_optimizer) {
      std::string why;
      P.optimizer = Optimizer::create(cs, P.plugins(), &why, logger);
      if (!P.optimizer) {
        err = fmt::format("{}: {}", config.file.empty() ? std::string("controller") : config.file, why);
        return nullptr;
      }
    }
  } catch (const ConfigError& e) {
    err = e.what();
    return nullptr;
  } catch (const std::exception& e) {
    err = fmt::format("{}: building the pipeline failed: {}", config.file, e.what());
    return nullptr;
  }
  return lp;
}

}  // namespace mppi
