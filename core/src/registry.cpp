// registry.cpp - plugin discovery, search levels, shadowing, loading through
// Boost.DLL and object lifetime. Manifests are read from the files first by
// manifest_reader.cpp, before any library code runs.
#include "mppi/registry.hpp"

#include "mppi/config.hpp"  // nearest_match()

#include <dlfcn.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <system_error>
#include <vector>

#include <boost/dll/shared_library.hpp>
#include <fmt/format.h>

#ifndef MPPI_BUILD_PLUGIN_DIR
#define MPPI_BUILD_PLUGIN_DIR ""
#endif
#ifndef MPPI_INSTALL_PLUGIN_DIR
#define MPPI_INSTALL_PLUGIN_DIR ""
#endif

namespace mppi {
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Registry
// ---------------------------------------------------------------------------
namespace {



std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += sep;
    s += v[i];
  }
  return s;
}

std::vector<std::string> split_path_list(const char* text) {
  std::vector<std::string> out;
  if (!text) return out;
  std::string s(text), item;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t end = s.find(':', start);
    item = s.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (!item.empty()) out.push_back(item);
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

std::string absolute_path(const std::string& p) {
  std::error_code ec;
  fs::path a = fs::absolute(p, ec);
  if (ec) return p;
  return a.lexically_normal().string();
}

bool looks_like_library(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.size() >= 3 && name.compare(name.size() - 3, 3, ".so") == 0) return true;
  return name.find(".so.") != std::string::npos;
}

/// Extracts the dlerror part of a Boost.DLL load exception.
std::string dlerror_text(const std::string& what) {
  static const std::string key = "dlerror system message: ";
  const std::size_t a = what.find(key);
  if (a == std::string::npos) return what;
  const std::size_t start = a + key.size();
  std::size_t end = what.rfind("): ");
  if (end == std::string::npos || end < start) end = what.rfind(')');
  if (end == std::string::npos || end < start) return what.substr(start);
  return what.substr(start, end - start);
}

/// "<folder of the loaded libmppi_core>/mppi/plugins", or "".
std::string core_library_plugin_dir() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&core_library_plugin_dir), &info) == 0 || !info.dli_fname)
    return "";
  std::error_code ec;
  fs::path lib = fs::canonical(info.dli_fname, ec);
  if (ec) return "";
  return (lib.parent_path() / "mppi" / "plugins").string();
}

/// True when the loaded core is a libmppi_core shared library outside the
/// build tree it was built in (an installed or relocated copy).
bool core_is_outside_build_tree() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&core_library_plugin_dir), &info) == 0 || !info.dli_fname) return false;
  if (fs::path(info.dli_fname).filename().string().rfind("libmppi_core", 0) != 0) return false;
  const std::string here = core_library_plugin_dir();
  std::error_code ec;
  return !here.empty() && here != MPPI_BUILD_PLUGIN_DIR && !fs::equivalent(here, MPPI_BUILD_PLUGIN_DIR, ec);
}

/// "" when neither `path` nor its folder may be written by others than the
/// owner; else the one-line reason.
std::string writable_by_others(const std::string& path) {
  struct stat st {};
  auto mode_text = [](mode_t m) { return fmt::format("{:04o}", static_cast<unsigned>(m & 07777)); };
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & (S_IWGRP | S_IWOTH)))
    return fmt::format("the plugin library is {}-writable (mode {}): others could replace its code; "
                       "chmod go-w {}", (st.st_mode & S_IWOTH) ? "world" : "group", mode_text(st.st_mode), path);
  const std::string dir = fs::path(path).parent_path().string();
  if (!dir.empty() && ::stat(dir.c_str(), &st) == 0 && (st.st_mode & (S_IWGRP | S_IWOTH)))
    return fmt::format("its folder {} is {}-writable (mode {}): others could put or replace libraries there; "
                       "chmod go-w {}", dir, (st.st_mode & S_IWOTH) ? "world" : "group", mode_text(st.st_mode), dir);
  return "";
}

}  // namespace

bool RegistryOptions::default_refuse_writable() {
  const char* v = std::getenv("MPPI_PLUGIN_REFUSE_WRITABLE");
  return v && std::strcmp(v, "1") == 0;
}

struct Registry::Impl {
  RegistryOptions options;
  std::vector<SearchLevel> levels;
  std::vector<PluginInfo> plugins;
  std::vector<std::string> problems;
  std::map<std::string, std::size_t> active;  ///< name -> index into plugins

  mutable std::mutex mutex;
  mutable std::map<std::string, std::weak_ptr<boost::dll::shared_library>> loaded;

  void scan_file(const std::string& file, int level, std::set<std::string>* seen_at_level);
  void scan_entry(const std::string& entry, int level, bool report_missing,
                  std::set<std::string>* seen_at_level);
  void resolve();
  std::string searched_text() const;
};

void Registry::Impl::scan_file(const std::string& file, int level,
                               std::set<std::string>* seen_at_level) {
  std::error_code ec;
  std::string canonical = fs::canonical(file, ec).string();
  if (ec) canonical = file;
  // libfoo.so and libfoo.so.1 (a symlink) are one library.
  if (!seen_at_level->insert(canonical).second) return;
  std::vector<Manifest> records;
  std::string why;
  if (!read_manifests(file, &records, &why)) {
    problems.push_back(fmt::format("{}: skipped: {}", file, why));
    return;
  }
  if (const std::string w = writable_by_others(canonical); !w.empty()) {
    if (options.refuse_writable) {
      problems.push_back(fmt::format("{}: skipped: {} (MPPI_PLUGIN_REFUSE_WRITABLE=1)", file, w));
      if (options.logger) options.logger->warn(problems.back());
      return;
    }
    problems.push_back(fmt::format("{}: warning: {}; MPPI_PLUGIN_REFUSE_WRITABLE=1 refuses such libraries", file, w));
    if (options.logger) options.logger->warn(problems.back());
  }
  for (const Manifest& m : records) {
    PluginInfo info;
    info.name = m.name;
    info.kind = static_cast<PluginKind>(m.kind);
    info.version = m.version;
    info.description = m.description;
    info.compiler = m.compiler;
    info.factory = m.factory;
    info.library = absolute_path(file);
    info.abi_version = m.abi_version;
    info.eigen_max_align = m.eigen_max_align;
    info.flags = m.flags;
    info.level = level;
    if (m.abi_version != kAbiVersion)
      problems.push_back(fmt::format(
          "{}: plugin '{}' was built for plugin ABI version {}, this mppi core has ABI version {}; "
          "it cannot be created until it is rebuilt against this mppi",
          info.library, info.name, m.abi_version, kAbiVersion));
    else if (m.eigen_max_align != EIGEN_MAX_ALIGN_BYTES)
      problems.push_back(fmt::format(
          "{}: plugin '{}' was built with EIGEN_MAX_ALIGN_BYTES={}, this mppi core uses {}; "
          "rebuild it with mppi_add_plugin() from this mppi's CMake package",
          info.library, info.name, m.eigen_max_align, EIGEN_MAX_ALIGN_BYTES));
    plugins.push_back(std::move(info));
  }
}

void Registry::Impl::scan_entry(const std::string& entry, int level, bool report_missing,
                                std::set<std::string>* seen_at_level) {
  std::error_code ec;
  const fs::path p(entry);
  const auto st = fs::status(p, ec);
  if (ec || !fs::exists(st)) {
    if (report_missing)
      problems.push_back(fmt::format("{}: skipped: no such file or directory (from {})", entry,
                                     levels[level].name));
    return;
  }
  if (fs::is_directory(st)) {
    std::vector<std::string> files;
    for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec)) {
      std::error_code ec2;
      if (!it->is_regular_file(ec2) || ec2) continue;
      if (looks_like_library(it->path())) files.push_back(it->path().string());
    }
    if (ec)
      problems.push_back(fmt::format("{}: cannot list directory: {}", entry, ec.message()));
    std::sort(files.begin(), files.end());
    for (const auto& f : files) scan_file(f, level, seen_at_level);
  } else {
    scan_file(entry, level, seen_at_level);
  }
}

void Registry::Impl::resolve() {
  // Winner of each name: the first entry in search order. Later entries at the
  // same level are duplicates (an error on create), later levels are shadowed.
  for (std::size_t i = 0; i < plugins.size(); ++i) {
    PluginInfo& p = plugins[i];
    auto it = active.find(p.name);
    if (it == active.end()) {
      active.emplace(p.name, i);
      continue;
    }
    const PluginInfo& winner = plugins[it->second];
    if (winner.level == p.level) {
      if (plugins[it->second].duplicate_of.empty()) {
        plugins[it->second].duplicate_of = p.library;
        problems.push_back(fmt::format(
            "plugin '{}' is exported twice at search level '{}': {} and {}; creating it is an "
            "error until one of them is removed",
            p.name, levels[p.level].name, winner.library, p.library));
      }
      p.duplicate_of = winner.library;
    }
    p.shadowed = true;
    p.shadowed_by = winner.library;
  }
}

std::string Registry::Impl::searched_text() const {
  std::vector<std::string> parts;
  for (const auto& l : levels) {
    if (l.paths.empty())
      parts.push_back(fmt::format("{}: (none)", l.name));
    else
      parts.push_back(fmt::format("{}: {}", l.name, join(l.paths, ", ")));
  }
  return join(parts, "; ");
}

Registry::Registry(RegistryOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.options = std::move(options);
  SearchLevel yaml{"plugin_paths", {}};
  for (const auto& p : d.options.plugin_paths)
    if (!p.empty()) yaml.paths.push_back(absolute_path(p));
  SearchLevel env{"MPPI_PLUGIN_PATH", {}};
  if (d.options.use_environment)
    for (const auto& p : split_path_list(std::getenv("MPPI_PLUGIN_PATH")))
      env.paths.push_back(absolute_path(p));
  SearchLevel build{"build tree", {}};
  if (d.options.use_build_tree && std::strlen(MPPI_BUILD_PLUGIN_DIR) > 0) {
    // Only a core loaded from its build tree searches it: an installed (or
    // relocated) libmppi_core never picks up the plugins of the tree it was built in.
    if (!core_is_outside_build_tree()) build.paths.push_back(MPPI_BUILD_PLUGIN_DIR);
  }
  SearchLevel install{"install prefix", {}};
  if (d.options.use_install_prefix) {
    if (std::strlen(MPPI_INSTALL_PLUGIN_DIR) > 0) install.paths.push_back(MPPI_INSTALL_PLUGIN_DIR);
    // A relocated install: plugins sit in <dir of libmppi_core>/mppi/plugins.
    const std::string here = core_library_plugin_dir();
    std::error_code ec;
    auto same = [&](const std::string& a) {
      return fs::equivalent(a, here, ec) || a == here;
    };
    // Never the build tree's folder (that is level 3, even when it is switched off).
    if (!here.empty() && fs::is_directory(here, ec) && !same(MPPI_BUILD_PLUGIN_DIR) &&
        std::none_of(install.paths.begin(), install.paths.end(), same))
      install.paths.push_back(here);
  }
  d.levels = {yaml, env, build, install};

  for (int level = 0; level < static_cast<int>(d.levels.size()); ++level) {
    std::set<std::string> seen;
    const bool user_given = level < 2;  // the build tree or prefix may legitimately be absent
    for (const auto& entry : d.levels[level].paths) d.scan_entry(entry, level, user_given, &seen);
  }
  d.resolve();
}

Registry::~Registry() = default;

const std::vector<SearchLevel>& Registry::search_levels() const { return impl_->levels; }
const std::vector<PluginInfo>& Registry::plugins() const { return impl_->plugins; }
const std::vector<std::string>& Registry::problems() const { return impl_->problems; }

const PluginInfo* Registry::find(const std::string& name) const {
  auto it = impl_->active.find(name);
  return it == impl_->active.end() ? nullptr : &impl_->plugins[it->second];
}

std::shared_ptr<Plugin> Registry::create(const std::string& name, PluginKind expected,
                                         std::string* error) const {
  const Impl& d = *impl_;
  auto fail = [&](const std::string& why) -> std::shared_ptr<Plugin> {
    if (error) *error = why;
    return nullptr;
  };
  std::vector<std::string> same_kind;
  for (const auto& p : d.plugins)
    if (!p.shadowed && p.kind == expected) same_kind.push_back(p.name);
  const std::string kind = to_string(expected);
  const std::string known =
      same_kind.empty() ? fmt::format("no {} plugins are known", kind)
                        : fmt::format("known {} plugins: {}", kind, join(same_kind, ", "));

  const PluginInfo* info = find(name);
  if (!info) {
    std::string suggestion;
    if (std::string hint = nearest_match(name, same_kind); !hint.empty()) {
      suggestion = fmt::format("; did you mean '{}'?", hint);
    } else {
      // A near name of another kind is still a useful hint, with its kind.
      std::vector<std::string> all;
      for (const auto& p : d.plugins)
        if (!p.shadowed) all.push_back(p.name);
      hint = nearest_match(name, all);
      if (const PluginInfo* other = hint.empty() ? nullptr : find(hint))
        suggestion = fmt::format("; did you mean '{}' (a {} plugin)?", hint, to_string(other->kind));
    }
    if (same_kind.empty())
      return fail(fmt::format("{} plugin '{}' not found ({}){}; searched: {}", kind, name, known,
                              suggestion, d.searched_text()));
    return fail(fmt::format("unknown {} plugin '{}' ({}){}", kind, name, known, suggestion));
  }
  if (!info->duplicate_of.empty())
    return fail(fmt::format(
        "plugin '{}' is exported by two libraries at search level '{}': {} and {}; remove one "
        "or move it to another search level",
        name, d.levels[info->level].name, info->library, info->duplicate_of));
  if (info->kind != expected)
    return fail(fmt::format("plugin '{}' (library {}) is a {} plugin, but a {} plugin is needed "
                            "here ({})",
                            name, info->library, to_string(info->kind), kind, known));
  if (info->abi_version != kAbiVersion)
    return fail(fmt::format(
        "plugin '{}' (library {}) was built for plugin ABI version {}, but this mppi core has ABI "
        "version {}; rebuild the plugin against this mppi",
        name, info->library, info->abi_version, kAbiVersion));
  if (info->eigen_max_align != EIGEN_MAX_ALIGN_BYTES)
    return fail(fmt::format(
        "plugin '{}' (library {}) was built with EIGEN_MAX_ALIGN_BYTES={}, but this mppi core "
        "uses {}; rebuild it with mppi_add_plugin() from this mppi's CMake package",
        name, info->library, info->eigen_max_align, EIGEN_MAX_ALIGN_BYTES));

  std::shared_ptr<boost::dll::shared_library> lib;
  {
    std::lock_guard<std::mutex> lock(d.mutex);
    auto& slot = d.loaded[info->library];
    lib = slot.lock();
    if (!lib) {
      try {
        lib = std::make_shared<boost::dll::shared_library>(
            boost::dll::fs::path(info->library),
            boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
      } catch (const std::exception& e) {
        return fail(fmt::format("plugin '{}': cannot load library {}: {}", name, info->library,
                                dlerror_text(e.what())));
      }
      // A library with CUDA code stays loaded for the rest of the process
      // (RTLD_NODELETE on the handle just made): the CUDA runtime registered
      // its modules at load, and the kernels, graphs and device-function
      // handles made from them are not safe to tear down and register again
      // within one process, which a pipeline rebuilt from its YAML (a
      // lifecycle configure after cleanup, a tool that builds twice) would do.
      if (info->has_cuda()) ::dlopen(info->library.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
      slot = lib;
    }
  }
  // dlsym on the library's handle also searches its dependencies (a manifest
  // naming "abort" would get libc's): the symbol must be defined in the
  // library that carries the manifest.
  ::dlerror();
  void* sym = ::dlsym(lib->native(), info->factory.c_str());
  if (!sym)
    return fail(fmt::format("plugin '{}' (library {}): factory symbol '{}' not found; export the "
                            "plugin with MPPI_EXPORT_PLUGIN",
                            name, info->library, info->factory));
  {
    Dl_info where{};
    std::error_code ec;
    const bool inside = ::dladdr(sym, &where) != 0 && where.dli_fname &&
                        fs::equivalent(fs::path(where.dli_fname), fs::path(info->library), ec);
    if (!inside)
      return fail(fmt::format("plugin '{}' (library {}): factory symbol '{}' is not defined in that library "
                              "(it resolves to {}); the manifest must name the library's own "
                              "MPPI_EXPORT_PLUGIN factory",
                              name, info->library, info->factory,
                              where.dli_fname ? where.dli_fname : "an unknown object"));
  }
  Plugin* raw = nullptr;
  try {
    auto factory = reinterpret_cast<Plugin* (*)()>(sym);
    raw = factory();
  } catch (const std::exception& e) {
    return fail(fmt::format("plugin '{}' (library {}): constructor threw: {}", name,
                            info->library, e.what()));
  } catch (...) {
    return fail(fmt::format("plugin '{}' (library {}): constructor threw an unknown exception",
                            name, info->library));
  }
  if (!raw)
    return fail(fmt::format("plugin '{}' (library {}): factory '{}' returned null", name,
                            info->library, info->factory));
  // The deleter owns a reference to the library: it is unloaded only after
  // the last object made from it is gone.
  std::shared_ptr<Plugin> object(raw, [lib](Plugin* p) { delete p; });
  PluginKind actual;
  try {
    actual = object->kind();
  } catch (...) {
    return fail(fmt::format("plugin '{}' (library {}): kind() threw", name, info->library));
  }
  if (actual != info->kind)
    return fail(fmt::format("plugin '{}' (library {}): the manifest says {} but the object is a "
                            "{} plugin; fix the MPPI_EXPORT_PLUGIN line",
                            name, info->library, to_string(info->kind), to_string(actual)));
  return object;
}

}  // namespace mppi
