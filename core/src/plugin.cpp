#include "mppi/plugin.hpp"

#include <exception>

#include <fmt/format.h>

namespace mppi {

const char* to_string(PluginKind kind) {
  switch (kind) {
    case PluginKind::kDynamics: return "dynamics";
    case PluginKind::kCost: return "cost";
    case PluginKind::kSampler: return "sampler";
    case PluginKind::kSmoother: return "smoother";
    case PluginKind::kMapSource: return "map_source";
    case PluginKind::kTransport: return "transport";
    case PluginKind::kReference: return "reference";
    case PluginKind::kParameterization: return "parameterization";
  }
  return "unknown";
}

bool Plugin::init(const InitContext& ctx, std::string* error) {
  instance_ = ctx.instance;
  logger_ = ctx.logger;
  try {
    std::string why;
    if (!on_validate(&why)) {
      if (error) *error = fmt::format("{}: invalid configuration: {}", ctx.instance, why);
      return false;
    }
    on_init(ctx);
  } catch (const std::exception& e) {
    if (error) *error = fmt::format("{}: init failed: {}", ctx.instance, e.what());
    return false;
  } catch (...) {
    if (error) *error = fmt::format("{}: init failed with an unknown exception", ctx.instance);
    return false;
  }
  return true;
}

bool Plugin::parameter_changed(const std::string& name, std::string* error) {
  try {
    return on_parameter_changed(name, error);
  } catch (const std::exception& e) {
    if (error) *error = fmt::format("{}: parameter '{}' rejected: {}", instance_, name, e.what());
    return false;
  }
}

}  // namespace mppi
