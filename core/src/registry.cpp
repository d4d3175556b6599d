// registry.cpp - plugin discovery (ELF manifest reader), search levels,
// shadowing, loading through Boost.DLL and object lifetime.
//
// The manifest reader parses the ELF64 section headers of a file itself (no
// library code runs) and is written to be safe on arbitrary bytes: every
// offset and size is bounds-checked with overflow-free arithmetic before use,
// and all multi-byte values are read with memcpy (no unaligned loads).
#include "mppi/registry.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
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
// ELF manifest reader
// ---------------------------------------------------------------------------
namespace {

constexpr std::size_t kEhdrSize = 64;   // Elf64_Ehdr
constexpr std::size_t kShdrSize = 64;   // Elf64_Shdr
constexpr std::uint32_t kShtNobits = 8;
constexpr std::uint16_t kShnXindex = 0xffff;
constexpr char kSectionName[] = ".mppi_manifest";

template <class T>
T load_le(const unsigned char* p) {
  // Little-endian only (checked in the header); memcpy avoids unaligned access.
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

/// a + b <= limit without overflow.
bool fits(std::uint64_t offset, std::uint64_t length, std::uint64_t limit) {
  return offset <= limit && length <= limit - offset;
}

struct Section {
  std::uint32_t name = 0;
  std::uint32_t type = 0;
  std::uint64_t offset = 0;
  std::uint64_t size = 0;
  std::uint32_t link = 0;
};

Section read_section(const unsigned char* sh) {
  Section s;
  s.name = load_le<std::uint32_t>(sh + 0);
  s.type = load_le<std::uint32_t>(sh + 4);
  s.offset = load_le<std::uint64_t>(sh + 24);
  s.size = load_le<std::uint64_t>(sh + 32);
  s.link = load_le<std::uint32_t>(sh + 40);
  return s;
}

/// Index of the terminating NUL within [0, n), or -1.
int nul_index(const char* s, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (s[i] == '\0') return static_cast<int>(i);
  return -1;
}

bool is_identifier(const char* s) {
  if (!*s) return false;
  if (!(std::isalpha(static_cast<unsigned char>(*s)) || *s == '_')) return false;
  for (; *s; ++s)
    if (!(std::isalnum(static_cast<unsigned char>(*s)) || *s == '_')) return false;
  return true;
}

bool printable(const char* s) {
  for (; *s; ++s) {
    const auto c = static_cast<unsigned char>(*s);
    if (c < 0x20 || c == 0x7f) return false;
  }
  return true;
}

bool check_record(const Manifest& m, std::size_t index, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = fmt::format("manifest record {}: {}", index, why);
    return false;
  };
  if (m.magic != kManifestMagic) return fail("bad magic (not written by MPPI_EXPORT_PLUGIN)");
  if (m.kind < static_cast<std::uint32_t>(PluginKind::kDynamics) ||
      m.kind > static_cast<std::uint32_t>(PluginKind::kTransport))
    return fail(fmt::format("unknown plugin kind {}", m.kind));
  struct Field { const char* data; std::size_t size; const char* what; };
  const Field fields[] = {{m.name, sizeof m.name, "name"},
                          {m.version, sizeof m.version, "version"},
                          {m.factory, sizeof m.factory, "factory"},
                          {m.compiler, sizeof m.compiler, "compiler"},
                          {m.description, sizeof m.description, "description"}};
  for (const Field& f : fields) {
    if (nul_index(f.data, f.size) < 0) return fail(fmt::format("{} is not NUL-terminated", f.what));
    if (!printable(f.data)) return fail(fmt::format("{} contains control characters", f.what));
  }
  if (!is_identifier(m.name)) return fail("plugin name is not a C identifier");
  if (!is_identifier(m.factory)) return fail("factory symbol is not a C identifier");
  return true;
}

}  // namespace

bool read_manifests_from_memory(const unsigned char* data, std::size_t size,
                                std::vector<Manifest>* out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (out) out->clear();
  if (data == nullptr || size == 0) return fail("empty file (not an ELF file)");
  if (size < 4 || std::memcmp(data, "\x7f" "ELF", 4) != 0) return fail("not an ELF file");
  if (size < kEhdrSize) return fail("truncated ELF header");
  if (data[4] != 2) return fail("not a 64-bit ELF file");
  if (data[5] != 1) return fail("not a little-endian ELF file");

  const auto shoff = load_le<std::uint64_t>(data + 0x28);
  const auto shentsize = load_le<std::uint16_t>(data + 0x3A);
  std::uint64_t shnum = load_le<std::uint16_t>(data + 0x3C);
  std::uint32_t shstrndx = load_le<std::uint16_t>(data + 0x3E);
  if (shoff == 0) return fail("no section headers (stripped of sections?)");
  if (shentsize < kShdrSize) return fail(fmt::format("bad section header size {}", shentsize));
  if (!fits(shoff, shentsize, size)) return fail("truncated section header table");
  // Extended numbering: the real counts live in section 0.
  const Section s0 = read_section(data + shoff);
  if (shnum == 0) shnum = s0.size;
  if (shstrndx == kShnXindex) shstrndx = s0.link;
  if (shnum == 0) return fail("no sections");
  if (shnum > (size - shoff) / shentsize) return fail("truncated section header table");
  if (shstrndx >= shnum) return fail("bad section name table index");

  const Section strtab = read_section(data + shoff + shstrndx * std::uint64_t{shentsize});
  if (strtab.type == kShtNobits || !fits(strtab.offset, strtab.size, size))
    return fail("truncated section name table");
  const unsigned char* names = data + strtab.offset;

  const Section* found = nullptr;
  Section manifest_section;
  for (std::uint64_t i = 0; i < shnum; ++i) {
    const Section s = read_section(data + shoff + i * shentsize);
    if (s.name >= strtab.size) continue;
    const std::uint64_t room = strtab.size - s.name;
    if (room < sizeof kSectionName) continue;  // name plus NUL must fit
    if (std::memcmp(names + s.name, kSectionName, sizeof kSectionName) == 0) {
      manifest_section = s;
      found = &manifest_section;
      break;
    }
  }
  if (!found) return fail("no .mppi_manifest section (not an mppi plugin)");
  if (found->type == kShtNobits) return fail("empty .mppi_manifest section");
  if (!fits(found->offset, found->size, size)) return fail("truncated .mppi_manifest section");
  if (found->size == 0) return fail("empty .mppi_manifest section");
  if (found->size % sizeof(Manifest) != 0)
    return fail(fmt::format(".mppi_manifest section size {} is not a multiple of {} bytes",
                            found->size, sizeof(Manifest)));
  const std::uint64_t count = found->size / sizeof(Manifest);
  std::vector<Manifest> records;
  records.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(count, 1024)));
  for (std::uint64_t i = 0; i < count; ++i) {
    Manifest m;
    std::memcpy(&m, data + found->offset + i * sizeof(Manifest), sizeof(Manifest));
    if (!check_record(m, static_cast<std::size_t>(i), error)) return false;
    records.push_back(m);
  }
  if (out) *out = std::move(records);
  return true;
}

bool read_manifests(const std::string& path, std::vector<Manifest>* out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (out) out->clear();
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(fmt::format("cannot stat: {}", std::strerror(e)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail("not a regular file");
  }
  if (st.st_size == 0) {
    ::close(fd);
    return fail("empty file (not an ELF file)");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) return fail(fmt::format("cannot map: {}", std::strerror(errno)));
  const bool ok = read_manifests_from_memory(static_cast<const unsigned char*>(map), size, out, error);
  ::munmap(map, size);
  return ok;
}

// ---------------------------------------------------------------------------
// Registry
// ---------------------------------------------------------------------------
namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

/// Closest candidate within a tolerance that grows with the word, or "".
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  if (best.empty() || best_d > limit) {
    // A prefix is also a good hint ("quadratic" -> "quadratic_goal").
    for (const auto& c : candidates)
      if (word.size() >= 3 && c.rfind(word, 0) == 0) return c;
    return "";
  }
  return best;
}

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

}  // namespace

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
  if (d.options.use_build_tree && std::strlen(MPPI_BUILD_PLUGIN_DIR) > 0)
    build.paths.push_back(MPPI_BUILD_PLUGIN_DIR);
  SearchLevel install{"install prefix", {}};
  if (d.options.use_install_prefix && std::strlen(MPPI_INSTALL_PLUGIN_DIR) > 0)
    install.paths.push_back(MPPI_INSTALL_PLUGIN_DIR);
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
    std::string hint = closest(name, same_kind);
    if (hint.empty()) {
      std::vector<std::string> all;
      for (const auto& p : d.plugins)
        if (!p.shadowed) all.push_back(p.name);
      hint = closest(name, all);
    }
    const std::string suggestion = hint.empty() ? "" : fmt::format("; did you mean '{}'?", hint);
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
      slot = lib;
    }
  }
  if (!lib->has(info->factory))
    return fail(fmt::format("plugin '{}' (library {}): factory symbol '{}' not found; export the "
                            "plugin with MPPI_EXPORT_PLUGIN",
                            name, info->library, info->factory));
  Plugin* raw = nullptr;
  try {
    auto& factory = lib->get<Plugin*()>(info->factory);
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
