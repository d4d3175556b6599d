// run.yaml, the run manifest mppi_run and mppi_sim write beside every run:
// enough to run it again (`mppi_run --replay RUN_DIR`; mppi_sim: its
// command_line) and to tell which code ran it. Keys:
//   manifest_version, program (mppi_run or mppi_sim), command_line (argv),
//   working_directory, config_file,
//   seed (the effective controller.seed), trials ({trial, seed} each; --trials),
//   faults (--faults), core {version, abi, git_revision, git_dirty},
//   machine {cpu, cores, gpu, gpu_driver}, plugins ({instance, role, plugin,
//   library, version, sha256} each), config (the effective configuration
//   after every override, as YAML text).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/executive.hpp"

namespace mppi::apps {

struct Manifest {
  std::string program = "mppi_run";  ///< the program that wrote it (mppi_run --replay takes only its own)
  std::vector<std::string> command_line;
  std::string working_directory;
  std::string config_file;      ///< absolute path of the pipeline YAML (relative paths in it resolve there)
  std::string config_yaml;      ///< effective configuration
  long long seed = 0;
  std::vector<long long> trial_seeds;  ///< --trials only
  std::string faults;
  std::string backend;          ///< controller.backend (the GPU is recorded for cuda and auto)
  std::vector<mppi::Executive::PluginRecord> plugins;
};

/// SHA-256 of a file as 64 hex digits ("" when it cannot be read).
std::string sha256_file(const std::string& path);

/// Writes <dir>/run.yaml (atomically). False + one-line reason.
bool write_manifest(const std::string& dir, const Manifest& m, std::string* error);

/// A run.yaml larger than this is refused unread.
constexpr std::uintmax_t kMaxManifestBytes = 16u << 20;

/// Reads <dir>/run.yaml (program, config_file, config_yaml, faults, seed, trial_seeds).
/// False + one-line reason.
bool read_manifest(const std::string& dir, Manifest* m, std::string* error);
/// The same on text (`path` names it in messages); fuzzed (tests/fuzz/fuzz_run_manifest.cpp).
bool parse_manifest(const std::string& text, const std::string& path, Manifest* m, std::string* error);

}  // namespace mppi::apps
