// mppi/registry.hpp - finds plugin libraries, checks their manifests, makes objects.
//
// Search order (highest precedence first); a plugin name found again at a
// lower level is *shadowed* (listed, never used); two libraries exporting the
// same name at the same level are an error for that name:
//   1. the pipeline YAML's `plugin_paths` (directories or library files)
//   2. MPPI_PLUGIN_PATH (colon-separated directories or files)
//   3. the build tree's plugin folder (build/lib/mppi/plugins)
//   4. the install prefix's plugin folder (<prefix>/lib/mppi/plugins)
// Every library's manifests (mppi/abi.hpp) are read from the ELF file before
// any of its code runs. Only when a plugin is created is its library loaded
// (Boost.DLL, RTLD_NOW | RTLD_LOCAL); the returned shared_ptr's deleter holds
// the library, so nothing is unloaded under a live object.
// Plugins are trusted code: the registry protects against mistakes (wrong ABI,
// wrong kind, missing symbols), not against malicious libraries.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mppi/abi.hpp"
#include "mppi/plugin.hpp"

namespace mppi {

struct PluginInfo {
  std::string name;
  PluginKind kind = PluginKind::kDynamics;
  std::string version;
  std::string description;
  std::string compiler;
  std::string factory;          ///< extern "C" factory symbol
  std::string library;          ///< absolute path of the library file
  std::uint32_t abi_version = 0;
  std::uint32_t eigen_max_align = 0;
  std::uint32_t flags = 0;      ///< kManifestHasCuda, ...
  int level = 0;                ///< index into Registry::search_levels()
  bool shadowed = false;        ///< a higher-precedence library exports the same name
  std::string shadowed_by;      ///< library path of the winner
  /// Another library exporting the same name at the same level ("" if none);
  /// creating a plugin whose winner has a duplicate is an error.
  std::string duplicate_of;
  bool has_cuda() const { return (flags & kManifestHasCuda) != 0; }
};

struct SearchLevel {
  std::string name;                ///< "plugin_paths", "MPPI_PLUGIN_PATH", "build tree", "install prefix"
  std::vector<std::string> paths;  ///< as searched, in order
};

struct RegistryOptions {
  std::vector<std::string> plugin_paths;  ///< from YAML (absolute, or relative to the cwd)
  bool use_environment = true;            ///< read MPPI_PLUGIN_PATH
  bool use_build_tree = true;
  bool use_install_prefix = true;
  /// A plugin library, or the folder holding it, that users other than its
  /// owner may write to (group- or world-writable) is reported in problems()
  /// and through `logger`; with refuse_writable it is skipped. Default: the
  /// environment variable MPPI_PLUGIN_REFUSE_WRITABLE set to 1.
  bool refuse_writable = default_refuse_writable();
  /// Receives the warnings above while the registry scans (may be null).
  Logger* logger = nullptr;

  static bool default_refuse_writable();
};

/// Reads every mppi::Manifest record from the ".mppi_manifest" section of an
/// ELF shared object without loading it. Returns false with a one-line reason
/// ("not an ELF file", "no .mppi_manifest section", "truncated section", ...).
/// Pure file parsing: safe on corrupted input (fuzzed).
bool read_manifests(const std::string& path, std::vector<Manifest>* out, std::string* error);
/// Same, on bytes already in memory.
bool read_manifests_from_memory(const unsigned char* data, std::size_t size,
                                std::vector<Manifest>* out, std::string* error);

class Registry {
 public:
  /// Scans all levels at construction. Problems with single files (not a
  /// library, corrupt manifest, ABI mismatch) are collected in problems(),
  /// they do not stop the scan.
  explicit Registry(RegistryOptions options = {});
  ~Registry();
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  const std::vector<SearchLevel>& search_levels() const;
  /// Every plugin found, shadowed ones included, in search order.
  const std::vector<PluginInfo>& plugins() const;
  /// One-line descriptions of files that were skipped and why.
  const std::vector<std::string>& problems() const;
  /// The active (unshadowed) plugin of that name, or null.
  const PluginInfo* find(const std::string& name) const;

  /// Loads the library (if not yet loaded) and calls the factory. On failure
  /// returns null and writes one line to *error: unknown name (with the known
  /// plugins of that kind and the nearest match), wrong kind, duplicate name at
  /// one level, ABI or Eigen-alignment mismatch, dlopen failure (dlerror text),
  /// missing factory symbol, factory that throws or returns null.
  std::shared_ptr<Plugin> create(const std::string& name, PluginKind expected,
                                 std::string* error) const;

  template <class T>
  std::shared_ptr<T> create_as(const std::string& name, PluginKind expected,
                               std::string* error) const {
    auto p = create(name, expected, error);
    return std::dynamic_pointer_cast<T>(p);
  }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mppi
