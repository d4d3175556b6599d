#include "mppi/pipeline.hpp"

#include <exception>

#include <fmt/format.h>

namespace mppi {

LoadedPipeline::~LoadedPipeline() {
  parameters.clear();
  optimizer.reset();
  transport.reset();
  costs.clear();
  reference.reset();
  parameterization.reset();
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
  p.parameterization = parameterization;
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
std::shared_ptr<T> make(const InstanceConfig& inst, PluginKind kind, const Registry& reg, RuntimeParameters* params,
                        std::string* error) {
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
  auto decl = std::make_unique<ParameterDeclarer>();
  obj->declare_parameters(*decl);
  apply_parameters(inst, *decl);  // throws ConfigError with file:line:col
  params->add(instance_of(inst), inst.plugin, obj.get(), std::move(decl));
  return obj;
}

/// Wraps `inner` in the instance's decorators, innermost first; each is
/// initialised by `init` once it holds the one inside.
template <class Base, class Decorator, class Init>
std::shared_ptr<Base> decorate(std::shared_ptr<Base> inner, const InstanceConfig& inst, PluginKind kind,
                               const Registry& reg, RuntimeParameters* params, Init&& init, std::string* error) {
  for (const auto& d : inst.decorators) {
    std::shared_ptr<Base> outer = make<Base>(d, kind, reg, params, error);
    if (!outer) return nullptr;
    Decorator* dec = outer->as_decorator();
    if (!dec) {
      *error = fmt::format("{}: plugin '{}' is a {} but not a decorator (it cannot wrap '{}'); list it as the "
                           "instance's plugin instead", where(d), d.plugin, to_string(kind), inst.plugin);
      return nullptr;
    }
    dec->set_inner(inner);
    if (!init(*outer, d)) return nullptr;
    inner = outer;
  }
  return inner;
}

/// controller.failsafe against the core's modes and the dynamics' own.
bool resolve_failsafe(const std::string& mode, const Dynamics& dyn, const InstanceConfig& dyn_inst, int* out,
                      std::string* error) {
  if (mode == "stop") { *out = LoadedPipeline::kFailsafeStop; return true; }
  if (mode == "nominal") { *out = LoadedPipeline::kFailsafeNominal; return true; }
  const std::vector<std::string> modes = dyn.failsafe_modes();
  for (std::size_t i = 0; i < modes.size(); ++i)
    if (modes[i] == mode) { *out = static_cast<int>(i); return true; }
  std::vector<std::string> all = {"nominal", "stop"};
  all.insert(all.end(), modes.begin(), modes.end());
  std::string list;
  for (const auto& m : all) list += (list.empty() ? "" : ", ") + m;
  const std::string near = nearest_match(mode, all);
  *error = fmt::format("controller.failsafe: '{}' is not a failsafe mode of dynamics plugin '{}' (modes: {}){}", mode,
                       dyn_inst.plugin, list, near.empty() ? "" : fmt::format("; did you mean '{}'?", near));
  return false;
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
    P.dynamics = make<Dynamics>(config.dynamics, PluginKind::kDynamics, registry, &P.parameters, &err);
    if (!P.dynamics) return nullptr;
    InstanceConfig world_inst = config.world, map_inst = config.map;
    if (!world_inst.present && map_inst.present) {  // a single source serves as both
      world_inst = map_inst;
      map_inst = InstanceConfig{};
    }
    if (world_inst.present) {
      P.world = make<MapSource>(world_inst, PluginKind::kMapSource, registry, &P.parameters, &err);
      if (!P.world) return nullptr;
    }
    if (map_inst.present) {
      P.map = make<MapSource>(map_inst, PluginKind::kMapSource, registry, &P.parameters, &err);
      if (!P.map) return nullptr;
    }
    if (config.reference.present && !config.reference.plugin.empty()) {
      P.reference = make<ReferenceProvider>(config.reference, PluginKind::kReference, registry, &P.parameters, &err);
      if (!P.reference) return nullptr;
    }
    P.sampler = make<Sampler>(config.sampler, PluginKind::kSampler, registry, &P.parameters, &err);
    if (!P.sampler) return nullptr;
    if (!config.smoother.plugin.empty()) {
      P.smoother = make<Smoother>(config.smoother, PluginKind::kSmoother, registry, &P.parameters, &err);
      if (!P.smoother) return nullptr;
    }
    if (config.parameterization.present && !config.parameterization.plugin.empty()) {
      P.parameterization = make<Parameterization>(config.parameterization, PluginKind::kParameterization, registry,
                                                  &P.parameters, &err);
      if (!P.parameterization) return nullptr;
    }
    for (const auto& ci : config.costs) {
      auto c = make<Cost>(ci, PluginKind::kCost, registry, &P.parameters, &err);
      if (!c) return nullptr;
      P.costs.push_back({c, ci.weight});
    }
    if (options.with_transport && !config.transport.plugin.empty()) {
      P.transport = make<Transport>(config.transport, PluginKind::kTransport, registry, &P.parameters, &err);
      if (!P.transport) return nullptr;
    }

    // 3. init in order.
    InitContext base;
    base.backend = (cs.backend == BackendChoice::kCuda
#if defined(MPPI_WITH_CUDA)
                    || cs.backend == BackendChoice::kAuto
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
    // CPU backend: refuse a problem whose rollout buffers cannot fit before
    // any other plugin (or the optimizer) allocates for K rollouts.
    if (base.backend == Backend::kCpu && !check_optimizer_memory(cs, P.dynamics->nx(), P.dynamics->nu(), &err)) {
      err = fmt::format("{}: {}", config.file, err);
      return nullptr;
    }
    {
      std::string why;
      if (!P.dynamics->bind_pose_layout(&why)) {
        err = fmt::format("{}: plugin '{}': {}", where(config.dynamics), config.dynamics.plugin, why);
        return nullptr;
      }
      if (!resolve_failsafe(cs.failsafe, *P.dynamics, config.dynamics, &P.failsafe_mode, &why)) {
        err = fmt::format("{}: {}", config.file, why);
        return nullptr;
      }
    }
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
    if (P.world) P.world_grid = std::make_unique<VoxelGrid>();
    if (P.map) P.map_grid = std::make_unique<VoxelGrid>();
    if (P.reference) {
      InitContext ctx = base;
      ctx.map = P.controller_map();  // allocated, filled by the map sources after this init
      ctx.world = P.world_grid.get();
      if (!init(*P.reference, config.reference, ctx)) return nullptr;
      base.reference_extensions = P.reference->extension_names();
      if (static_cast<int>(base.reference_extensions.size()) > kReferenceExtensionSize) {
        err = fmt::format("{}: plugin '{}' declares {} extension values; a Reference holds at most {}",
                          where(config.reference), config.reference.plugin, base.reference_extensions.size(),
                          kReferenceExtensionSize);
        return nullptr;
      }
      base.reference = &P.reference->current();
    }
    if (P.world) {
      InitContext ctx = base;
      ctx.map = P.world_grid.get();
      if (!init(*P.world, world_inst, ctx)) return nullptr;
      P.world = decorate<MapSource, MapSourceDecorator>(
          P.world, world_inst, PluginKind::kMapSource, registry, &P.parameters,
          [&](Plugin& d, const InstanceConfig& di) { return init(d, di, ctx); }, &err);
      if (!P.world) return nullptr;
      if (!initialize(*P.world, world_inst, *P.world_grid)) return nullptr;
      P.geometry = P.world->geometry();
    }
    if (P.map) {
      InitContext ctx = base;
      ctx.world = P.world_grid.get();
      ctx.geometry = P.geometry;
      ctx.map = P.map_grid.get();
      if (!init(*P.map, map_inst, ctx)) return nullptr;
      P.map = decorate<MapSource, MapSourceDecorator>(
          P.map, map_inst, PluginKind::kMapSource, registry, &P.parameters,
          [&](Plugin& d, const InstanceConfig& di) { return init(d, di, ctx); }, &err);
      if (!P.map) return nullptr;
      if (!initialize(*P.map, map_inst, *P.map_grid)) return nullptr;
    }
    VoxelGrid* cmap = P.controller_map();
    if (P.reference) {
      InitContext ctx = base;
      ctx.map = cmap;
      ctx.world = P.world_grid.get();
      try {
        P.reference->on_maps_ready(ctx);
      } catch (const std::exception& e) {
        err = fmt::format("{}: {}", where(config.reference), e.what());
        return nullptr;
      }
    }

    if (!init(*P.sampler, config.sampler, base)) return nullptr;
    if (P.smoother && !init(*P.smoother, config.smoother, base)) return nullptr;
    if (P.parameterization) {
      if (!init(*P.parameterization, config.parameterization, base)) return nullptr;
      std::string why;
      if (!P.parameterization->bind(cs.horizon, P.dynamics->nu(), static_cast<float>(cs.dt), &why)) {
        err = fmt::format("{}: {}", where(config.parameterization), why);
        return nullptr;
      }
    }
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
      P.transport = decorate<Transport, TransportDecorator>(
          P.transport, config.transport, PluginKind::kTransport, registry, &P.parameters,
          [&](Plugin& d, const InstanceConfig& di) { return init(d, di, ctx); }, &err);
      if (!P.transport) return nullptr;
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
