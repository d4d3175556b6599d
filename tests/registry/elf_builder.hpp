// Builds small ELF64 images with a .mppi_manifest section (tests and fuzz corpus).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mppi/abi.hpp"

namespace mppi_test {

inline mppi::Manifest make_manifest(const char* name, mppi::PluginKind kind) {
  mppi::Manifest m;
  std::memset(&m, 0, sizeof m);
  m.magic = mppi::kManifestMagic;
  m.abi_version = mppi::kAbiVersion;
  m.kind = static_cast<std::uint32_t>(kind);
  m.eigen_max_align = EIGEN_MAX_ALIGN_BYTES;
  std::strncpy(m.name, name, sizeof m.name - 1);
  std::strncpy(m.version, "1.0.0", sizeof m.version - 1);
  std::string f = std::string("mppi_factory_") + name;
  std::strncpy(m.factory, f.c_str(), sizeof m.factory - 1);
  std::strncpy(m.compiler, "GNU 12.2.0", sizeof m.compiler - 1);
  std::strncpy(m.description, "synthetic", sizeof m.description - 1);
  return m;
}

/// ELF64 little-endian image: header, section data, then the section header
/// table [null, .shstrtab, <section_name>]. `payload` is the section's bytes.
inline std::vector<unsigned char> make_elf(const std::vector<unsigned char>& payload,
                                          const std::string& section_name = ".mppi_manifest") {
  std::vector<unsigned char> img(64, 0);
  const unsigned char ident[] = {0x7f, 'E', 'L', 'F', 2, 1, 1, 0};
  std::memcpy(img.data(), ident, sizeof ident);
  auto put16 = [&](std::size_t at, std::uint16_t v) { std::memcpy(&img[at], &v, 2); };
  auto put32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(&img[at], &v, 4); };
  auto put64 = [&](std::size_t at, std::uint64_t v) { std::memcpy(&img[at], &v, 8); };
  put16(0x10, 3);   // ET_DYN
  put16(0x12, 62);  // EM_X86_64
  put32(0x14, 1);
  put16(0x34, 64);  // e_ehsize
  // .shstrtab contents
  std::string strtab("\0.shstrtab\0", 11);
  const std::uint32_t name_off = static_cast<std::uint32_t>(strtab.size());
  strtab += section_name;
  strtab.push_back('\0');
  const std::uint64_t strtab_off = img.size();
  img.insert(img.end(), strtab.begin(), strtab.end());
  while (img.size() % 8) img.push_back(0);
  const std::uint64_t payload_off = img.size();
  img.insert(img.end(), payload.begin(), payload.end());
  while (img.size() % 8) img.push_back(0);
  const std::uint64_t shoff = img.size();
  img.resize(img.size() + 3 * 64, 0);
  auto shdr = [&](int i, std::uint32_t name, std::uint32_t type, std::uint64_t off,
                  std::uint64_t size) {
    const std::size_t at = shoff + static_cast<std::size_t>(i) * 64;
    put32(at + 0, name);
    put32(at + 4, type);
    put64(at + 24, off);
    put64(at + 32, size);
    put64(at + 48, 1);
  };
  shdr(1, 1, 3 /*SHT_STRTAB*/, strtab_off, strtab.size());
  shdr(2, name_off, 1 /*SHT_PROGBITS*/, payload_off, payload.size());
  put64(0x28, shoff);
  put16(0x3A, 64);  // e_shentsize
  put16(0x3C, 3);   // e_shnum
  put16(0x3E, 1);   // e_shstrndx
  return img;
}

inline std::vector<unsigned char> records(const std::vector<mppi::Manifest>& ms) {
  std::vector<unsigned char> out(ms.size() * sizeof(mppi::Manifest));
  if (!ms.empty()) std::memcpy(out.data(), ms.data(), out.size());
  return out;
}

}  // namespace mppi_test
