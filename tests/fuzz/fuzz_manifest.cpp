// libFuzzer target for the ELF manifest reader (never dlopen: plugins are
// trusted code, the reader is what must survive arbitrary files).
//   cmake -DMPPI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ ...; build fuzz_manifest
//   build/tests/fuzz_manifest tests/fuzz/corpus/manifest
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "mppi/registry.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<mppi::Manifest> out;
  std::string error;
  const bool ok = mppi::read_manifests_from_memory(data, size, &out, &error);
  // Invariants: failure leaves no records and a reason; success yields valid records.
  if (!ok) {
    if (!out.empty() || error.empty()) __builtin_trap();
  } else {
    for (const auto& m : out) {
      if (m.magic != mppi::kManifestMagic) __builtin_trap();
      if (m.kind < 1 || m.kind > static_cast<std::uint32_t>(mppi::PluginKind::kParameterization)) __builtin_trap();
      if (std::memchr(m.name, 0, sizeof m.name) == nullptr || m.name[0] == 0) __builtin_trap();
      if (std::memchr(m.factory, 0, sizeof m.factory) == nullptr) __builtin_trap();
      if (std::memchr(m.description, 0, sizeof m.description) == nullptr) __builtin_trap();
    }
  }
  return 0;
}
