// mppi/abi.hpp - plugin ABI: version, manifest layout and the export macro.
//
// Every plugin library carries one or more `mppi::Manifest` records in the ELF
// section ".mppi_manifest". The registry reads that section straight from the
// file *before* dlopen() runs any of the library's code, checks the ABI
// version, the Eigen alignment and the compiler, and only then loads the
// library (RTLD_NOW | RTLD_LOCAL) and calls the factory named in the record.
// The factory name is written explicitly in the manifest: no name mangling is
// guessed.
#pragma once

#include <cstdint>

#ifndef EIGEN_MAX_ALIGN_BYTES
#error "mppi: EIGEN_MAX_ALIGN_BYTES must be set project-wide (mppi_add_plugin() does this)"
#endif

namespace mppi {

/// Bumped whenever any interface in core/include/mppi changes incompatibly.
inline constexpr std::uint32_t kAbiVersion = 8;
/// "MPPIMAN1" little-endian.
inline constexpr std::uint64_t kManifestMagic = 0x314e414d4950504dULL;

enum class PluginKind : std::uint32_t {
  kDynamics = 1,
  kCost = 2,
  kSampler = 3,
  kSmoother = 4,
  kMapSource = 5,
  kTransport = 6,
  kReference = 7,
  kParameterization = 8,
};

const char* to_string(PluginKind kind);  // "dynamics", "cost", ..., "reference", "parameterization"

/// Fixed-layout, trivially copyable record; 512 bytes, 8-byte aligned, so
/// that records from several translation units concatenate without gaps.
struct alignas(8) Manifest {
  std::uint64_t magic;              ///< kManifestMagic
  std::uint32_t abi_version;        ///< kAbiVersion of the headers it was built with
  std::uint32_t kind;               ///< PluginKind
  std::uint32_t eigen_max_align;    ///< EIGEN_MAX_ALIGN_BYTES of the build
  std::uint32_t flags;              ///< kManifestHasCuda, ...
  char name[64];                    ///< plugin name used in YAML, [a-z0-9_]
  char version[24];                 ///< plugin version, semver
  char factory[72];                 ///< extern "C" symbol: mppi::Plugin* factory()
  char compiler[80];                ///< e.g. "GNU 12.2.0"
  char description[248];            ///< one line
};
static_assert(sizeof(Manifest) == 512, "Manifest layout is part of the ABI");

inline constexpr std::uint32_t kManifestHasCuda = 1u << 0;

}  // namespace mppi

#define MPPI_DETAIL_STR2(x) #x
#define MPPI_DETAIL_STR(x) MPPI_DETAIL_STR2(x)
#if defined(__clang__)
#define MPPI_DETAIL_COMPILER "Clang " __clang_version__
#elif defined(__GNUC__)
#define MPPI_DETAIL_COMPILER "GNU " MPPI_DETAIL_STR(__GNUC__) "." MPPI_DETAIL_STR(__GNUC_MINOR__) "." MPPI_DETAIL_STR(__GNUC_PATCHLEVEL__)
#else
#define MPPI_DETAIL_COMPILER "unknown"
#endif

#ifdef MPPI_PLUGIN_HAS_CUDA
#define MPPI_DETAIL_FLAGS ::mppi::kManifestHasCuda
#else
#define MPPI_DETAIL_FLAGS 0u
#endif

/// Export one plugin from a shared library.
///   MPPI_EXPORT_PLUGIN(my_ns::MyCost, kCost, my_cost, "1.0.0", "What it does")
/// `name` must be a C identifier; it is the name used in YAML.
/// A library may use the macro several times (in one or several files).
#define MPPI_EXPORT_PLUGIN(Class, Kind, name, version_str, description_str)                 \
  extern "C" __attribute__((visibility("default"))) ::mppi::Plugin* mppi_factory_##name() { \
    return new Class();                                                                     \
  }                                                                                         \
  extern "C" __attribute__((visibility("default"), used, section(".mppi_manifest")))        \
  const ::mppi::Manifest mppi_manifest_##name = {                                           \
      ::mppi::kManifestMagic, ::mppi::kAbiVersion,                                          \
      static_cast<std::uint32_t>(::mppi::PluginKind::Kind), EIGEN_MAX_ALIGN_BYTES,          \
      MPPI_DETAIL_FLAGS, #name, version_str, "mppi_factory_" #name, MPPI_DETAIL_COMPILER,   \
      description_str}
