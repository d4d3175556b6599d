// mppi/plugin.hpp - the base of every plugin and its lifecycle.
//
// Lifecycle (driven by the core, in this order):
//   1. construction by the library's factory (no work, no throwing preferred)
//   2. declare_parameters(): the plugin declares its parameters
//   3. the core validates the YAML namespace of this instance and assigns members
//   4. init(ctx): non-virtual; calls on_validate() (cross-parameter checks,
//      Ceres-style IsValid) then on_init(ctx); exceptions and failures are
//      turned into one-line errors naming the instance and plugin
//   5. use (hot-path calls must not allocate, lock or log)
//   6. destruction; the library stays loaded while any object made from it lives
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mppi/abi.hpp"
#include "mppi/parameters.hpp"
#include "mppi/types.hpp"

namespace mppi {

class Dynamics;
class VoxelGrid;
class WorldGeometry;  ///< opaque to the core: defined by the world library plugins share (mppi/world/geometry.hpp)
struct MissionSpec;
struct Reference;

enum class Backend { kCpu, kCuda };

/// Log sink handed to plugins; never call it from the hot path.
class Logger {
 public:
  enum class Level { kDebug, kInfo, kWarn, kError };
  virtual ~Logger() = default;
  virtual void log(Level level, const std::string& message) = 0;
  void info(const std::string& m) { log(Level::kInfo, m); }
  void warn(const std::string& m) { log(Level::kWarn, m); }
  void error(const std::string& m) { log(Level::kError, m); }
};

/// What the core tells a plugin at init. Members a given kind does not need
/// may be null; each plugin kind's header says which ones it may rely on.
struct InitContext {
  std::string instance;          ///< instance name from YAML, e.g. "costs.navigation"
  Backend backend = Backend::kCpu;
  int rollouts = 0;              ///< K
  int horizon = 0;               ///< T
  double dt = 0.0;               ///< controller step [s]
  double rate_hz = 0.0;          ///< control rate
  std::uint64_t seed = 0;        ///< run seed (trial seed)
  std::string output_dir;        ///< where run outputs go ("" if none)
  std::string config_dir;        ///< directory of the YAML file (resolve relative paths here)
  const Dynamics* dynamics = nullptr;   ///< the pipeline's prediction model
  VoxelGrid* map = nullptr;              ///< the controller's map (costs read it, map sources write it)
  const VoxelGrid* world = nullptr;      ///< ground-truth grid (map sources in the map role, simulators)
  const WorldGeometry* geometry = nullptr;  ///< exact ground-truth geometry, if the world has it
  const MissionSpec* mission = nullptr;  ///< the mission (reference providers, transports, simulators)
  /// Names of the reference provider's extension values (ReferenceProvider::extension_names()),
  /// known to every plugin initialised after the reference provider (all but dynamics and it).
  std::vector<std::string> reference_extensions;
  /// The provider's initial reference (ReferenceProvider::current() after its init), for plugins
  /// that prepare for it (e.g. a world keeping the approach to the last goal clear); null without a provider.
  const Reference* reference = nullptr;
  Logger* logger = nullptr;

  /// Index of a named Reference::extension value, or -1 when the pipeline's reference provider
  /// does not declare it.
  int reference_extension(const std::string& name) const {
    for (std::size_t i = 0; i < reference_extensions.size(); ++i)
      if (reference_extensions[i] == name) return static_cast<int>(i);
    return -1;
  }
};

/// Thrown by plugins for configuration problems; the core adds the instance.
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Plugin {
 public:
  virtual ~Plugin() = default;
  Plugin() = default;
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;

  virtual PluginKind kind() const = 0;

  /// Non-virtual wrappers, so the core can validate and log around every plugin.
  void declare_parameters(ParameterDeclarer& p) { on_declare_parameters(p); }
  /// Returns false and fills *error (one line) when the plugin rejects its
  /// configuration or on_init() throws.
  bool init(const InitContext& ctx, std::string* error);
  /// Called after a dynamic parameter changed (members already written).
  bool parameter_changed(const std::string& name, std::string* error);

  const std::string& instance_name() const { return instance_; }
  Logger* logger() const { return logger_; }
  /// True if this object offers a CUDA implementation of its hot path.
  virtual bool has_cuda() const { return false; }

 protected:
  virtual void on_declare_parameters(ParameterDeclarer& p) { (void)p; }
  /// Cross-parameter validation; return false with a one-line reason.
  virtual bool on_validate(std::string* error) const { (void)error; return true; }
  virtual void on_init(const InitContext& ctx) { (void)ctx; }
  virtual bool on_parameter_changed(const std::string& name, std::string* error) {
    (void)name; (void)error; return true;
  }

 private:
  std::string instance_;
  Logger* logger_ = nullptr;
};

}  // namespace mppi
