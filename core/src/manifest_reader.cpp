// manifest_reader.cpp - reads mppi::Manifest records from an ELF file's
// ".mppi_manifest" section without loading it (no library code runs).
//
// Written to be safe on arbitrary bytes (fuzzed by tests/fuzz/fuzz_manifest):
// every offset and size is bounds-checked with overflow-free arithmetic before
// use, multi-byte values are read with memcpy (no unaligned loads), and files
// are read with pread, only the headers and the manifest section.
// Depends on nothing but fmt, so the fuzzer can compile it on its own.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "mppi/registry.hpp"

namespace mppi {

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
      m.kind > static_cast<std::uint32_t>(PluginKind::kParameterization))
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

namespace {

/// Bytes to parse: a buffer, or a file read with pread (never mmap: a file
/// truncated while it is scanned, e.g. by a linker rewriting it, must give an
/// error, not SIGBUS). read() is only called on ranges checked against size.
class Source {
 public:
  virtual ~Source() = default;
  virtual bool read(std::uint64_t offset, std::size_t length, void* dst) const = 0;
  std::uint64_t size = 0;
};

class MemorySource final : public Source {
 public:
  MemorySource(const unsigned char* data, std::size_t n) : data_(data) { size = n; }
  bool read(std::uint64_t offset, std::size_t length, void* dst) const override {
    if (!fits(offset, length, size)) return false;
    std::memcpy(dst, data_ + offset, length);
    return true;
  }

 private:
  const unsigned char* data_;
};

class FileSource final : public Source {
 public:
  FileSource(int fd, std::uint64_t n) : fd_(fd) { size = n; }
  bool read(std::uint64_t offset, std::size_t length, void* dst) const override {
    if (!fits(offset, length, size)) return false;
    auto* p = static_cast<unsigned char*>(dst);
    while (length > 0) {
      const ssize_t got = ::pread(fd_, p, length, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;  // error, or the file became shorter
      p += got;
      offset += static_cast<std::uint64_t>(got);
      length -= static_cast<std::size_t>(got);
    }
    return true;
  }

 private:
  int fd_;
};

bool parse(const Source& src, std::vector<Manifest>* out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  const char* const changed = "read error (the file changed while it was read?)";
  const std::uint64_t size = src.size;
  if (size == 0) return fail("empty file (not an ELF file)");
  unsigned char ehdr[kEhdrSize] = {};
  if (!src.read(0, static_cast<std::size_t>(std::min<std::uint64_t>(size, kEhdrSize)), ehdr))
    return fail(changed);
  if (size < 4 || std::memcmp(ehdr, "\x7f" "ELF", 4) != 0) return fail("not an ELF file");
  if (size < kEhdrSize) return fail("truncated ELF header");
  if (ehdr[4] != 2) return fail("not a 64-bit ELF file");
  if (ehdr[5] != 1) return fail("not a little-endian ELF file");

  const auto shoff = load_le<std::uint64_t>(ehdr + 0x28);
  const auto shentsize = load_le<std::uint16_t>(ehdr + 0x3A);
  std::uint64_t shnum = load_le<std::uint16_t>(ehdr + 0x3C);
  std::uint32_t shstrndx = load_le<std::uint16_t>(ehdr + 0x3E);
  if (shoff == 0) return fail("no section headers (stripped of sections?)");
  if (shentsize < kShdrSize) return fail(fmt::format("bad section header size {}", shentsize));
  if (!fits(shoff, shentsize, size)) return fail("truncated section header table");
  unsigned char sh[kShdrSize];
  auto section = [&](std::uint64_t i, Section* s) {
    if (!src.read(shoff + i * shentsize, kShdrSize, sh)) return false;
    *s = read_section(sh);
    return true;
  };
  // Extended numbering: the real counts live in section 0.
  Section s0;
  if (!section(0, &s0)) return fail(changed);
  if (shnum == 0) shnum = s0.size;
  if (shstrndx == kShnXindex) shstrndx = s0.link;
  if (shnum == 0) return fail("no sections");
  if (shnum > (size - shoff) / shentsize) return fail("truncated section header table");
  if (shstrndx >= shnum) return fail("bad section name table index");

  Section strtab;
  if (!section(shstrndx, &strtab)) return fail(changed);
  if (strtab.type == kShtNobits || !fits(strtab.offset, strtab.size, size))
    return fail("truncated section name table");

  bool found = false;
  Section ms;
  char name[sizeof kSectionName];
  for (std::uint64_t i = 0; i < shnum && !found; ++i) {
    Section s;
    if (!section(i, &s)) return fail(changed);
    if (s.name >= strtab.size) continue;
    if (strtab.size - s.name < sizeof kSectionName) continue;  // name plus NUL must fit
    if (!src.read(strtab.offset + s.name, sizeof name, name)) return fail(changed);
    if (std::memcmp(name, kSectionName, sizeof kSectionName) == 0) {
      ms = s;
      found = true;
    }
  }
  if (!found) return fail("no .mppi_manifest section (not an mppi plugin)");
  if (ms.type == kShtNobits) return fail("empty .mppi_manifest section");
  if (!fits(ms.offset, ms.size, size)) return fail("truncated .mppi_manifest section");
  if (ms.size == 0) return fail("empty .mppi_manifest section");
  if (ms.size % sizeof(Manifest) != 0)
    return fail(fmt::format(".mppi_manifest section size {} is not a multiple of {} bytes",
                            ms.size, sizeof(Manifest)));
  const std::uint64_t count = ms.size / sizeof(Manifest);
  std::vector<Manifest> records;
  records.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(count, 1024)));
  for (std::uint64_t i = 0; i < count; ++i) {
    Manifest m;
    if (!src.read(ms.offset + i * sizeof(Manifest), sizeof(Manifest), &m)) return fail(changed);
    if (!check_record(m, static_cast<std::size_t>(i), error)) return false;
    records.push_back(m);
  }
  if (out) *out = std::move(records);
  return true;
}

}  // namespace

bool read_manifests_from_memory(const unsigned char* data, std::size_t size,
                                std::vector<Manifest>* out, std::string* error) {
  if (out) out->clear();
  if (data == nullptr || size == 0) {
    if (error) *error = "empty file (not an ELF file)";
    return false;
  }
  return parse(MemorySource(data, size), out, error);
}

bool read_manifests(const std::string& path, std::vector<Manifest>* out, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (out) out->clear();
  // O_NONBLOCK: opening a FIFO does not wait for a writer (it is then refused
  // as not a regular file); reads of a regular file are not affected.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return fail(fmt::format("cannot open: {}", std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(fmt::format("cannot stat: {}", std::strerror(e)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail(S_ISFIFO(st.st_mode) ? "a FIFO, not a regular file" : "not a regular file");
  }
  if (st.st_size == 0) {
    ::close(fd);
    return fail("empty file (not an ELF file)");
  }
  const bool ok = parse(FileSource(fd, static_cast<std::uint64_t>(st.st_size)), out, error);
  ::close(fd);
  if (!ok && out) out->clear();
  return ok;
}

}  // namespace mppi
