#include "manifest.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <openssl/evp.h>
#include <yaml-cpp/yaml.h>

#include "mppi/abi.hpp"

#ifndef MPPI_VERSION
#define MPPI_VERSION "unknown"
#endif
#ifndef MPPI_GIT_REVISION
#define MPPI_GIT_REVISION ""
#endif
#ifndef MPPI_GIT_DIRTY
#define MPPI_GIT_DIRTY 0
#endif

namespace fs = std::filesystem;

namespace mppi::apps {
namespace {

std::string first_line_after(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string v = line.substr(colon + 1);
    const auto b = v.find_first_not_of(" \t");
    return b == std::string::npos ? std::string() : v.substr(b);
  }
  return "";
}

// yaml-cpp quotes the offending character in some messages (a line break,
// a NUL): escaped, so that the error stays one line.
std::string one_line(const std::string& m) {
  std::string out;
  for (unsigned char c : m) {
    if (c < 0x20 || c == 0x7f) out += fmt::format("\\x{:02X}", c);
    else out += static_cast<char>(c);
  }
  return out;
}

std::string gpu_model() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/driver/nvidia/gpus", ec)) {
    const std::string m = first_line_after((e.path() / "information").string(), "Model");
    if (!m.empty()) return m;
  }
  return "";
}

std::string gpu_driver() {
  std::ifstream in("/proc/driver/nvidia/version");
  std::string line;
  std::getline(in, line);
  return line;
}

}  // namespace

std::string sha256_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  if (!ctx || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx);
    return "";
  }
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof(buf));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx, buf, static_cast<std::size_t>(in.gcount()));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  EVP_DigestFinal_ex(ctx, md, &n);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) hex += fmt::format("{:02x}", md[i]);
  return hex;
}

bool write_manifest(const std::string& dir, const Manifest& m, std::string* error) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "manifest_version" << YAML::Value << 1;
  e << YAML::Key << "program" << YAML::Value << m.program;
  e << YAML::Key << "command_line" << YAML::Value << YAML::Flow << m.command_line;
  e << YAML::Key << "working_directory" << YAML::Value << m.working_directory;
  e << YAML::Key << "config_file" << YAML::Value << m.config_file;
  e << YAML::Key << "seed" << YAML::Value << m.seed;
  if (!m.trial_seeds.empty()) {
    e << YAML::Key << "trials" << YAML::Value << YAML::BeginSeq;
    for (std::size_t i = 0; i < m.trial_seeds.size(); ++i)
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "trial" << YAML::Value << i << YAML::Key << "seed"
        << YAML::Value << m.trial_seeds[i] << YAML::EndMap;
    e << YAML::EndSeq;
  }
  e << YAML::Key << "faults" << YAML::Value << m.faults;
  e << YAML::Key << "core" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "version" << YAML::Value << MPPI_VERSION;
  e << YAML::Key << "abi" << YAML::Value << mppi::kAbiVersion;
  e << YAML::Key << "git_revision" << YAML::Value
    << (std::string(MPPI_GIT_REVISION).empty() ? std::string("unknown (not built from a git checkout)")
                                                : std::string(MPPI_GIT_REVISION));
  e << YAML::Key << "git_dirty" << YAML::Value << (MPPI_GIT_DIRTY != 0);
  e << YAML::EndMap;
  e << YAML::Key << "machine" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "cpu" << YAML::Value << first_line_after("/proc/cpuinfo", "model name");
  e << YAML::Key << "cores" << YAML::Value << std::thread::hardware_concurrency();
  if (m.backend != "cpu") {
    e << YAML::Key << "gpu" << YAML::Value << gpu_model();
    e << YAML::Key << "gpu_driver" << YAML::Value << gpu_driver();
  }
  e << YAML::EndMap;
  e << YAML::Key << "plugins" << YAML::Value << YAML::BeginSeq;
  for (const auto& p : m.plugins) {
    e << YAML::BeginMap;
    e << YAML::Key << "instance" << YAML::Value << p.instance;
    e << YAML::Key << "role" << YAML::Value << p.role;
    e << YAML::Key << "plugin" << YAML::Value << p.plugin;
    e << YAML::Key << "library" << YAML::Value << p.library;
    e << YAML::Key << "version" << YAML::Value << p.version;
    e << YAML::Key << "sha256" << YAML::Value << sha256_file(p.library);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "config" << YAML::Value << YAML::Literal << m.config_yaml;
  e << YAML::EndMap;
  if (!e.good()) {
    if (error) *error = fmt::format("run.yaml: {}", e.GetLastError());
    return false;
  }
  const fs::path path = fs::path(dir) / "run.yaml";
  const fs::path tmp = fs::path(dir) / "run.yaml.tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    if (m.program == "mppi_run")
      f << "# mppi run manifest: `mppi_run --replay " << dir << "` runs this again\n";
    else
      f << "# mppi run manifest of " << m.program << ": its command_line runs this again\n";
    f << e.c_str() << "\n";
    if (!f.good()) {
      if (error) *error = fmt::format("cannot write '{}'", tmp.string());
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    if (error) *error = fmt::format("cannot write '{}': {}", path.string(), ec.message());
    return false;
  }
  return true;
}

bool read_manifest(const std::string& dir, Manifest* m, std::string* error) {
  const std::string path = (fs::path(dir) / "run.yaml").string();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    if (error) *error = fmt::format("{}: no run manifest (a folder written by mppi_run holds run.yaml)", path);
    return false;
  }
  if (fs::file_size(path, ec) > kMaxManifestBytes) {
    if (error) *error = fmt::format("{}: larger than {} bytes: not a run manifest", path, kMaxManifestBytes);
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return parse_manifest(text.str(), path, m, error);
}

bool parse_manifest(const std::string& text, const std::string& path, Manifest* m, std::string* error) {
  try {
    const YAML::Node n = YAML::Load(text);
    if (!n.IsMap() || !n["config"] || !n["config_file"] || !n["config"].IsScalar() || !n["config_file"].IsScalar()) {
      if (error) *error = fmt::format("{}: not a run manifest (no 'config' or 'config_file' text)", path);
      return false;
    }
    m->config_yaml = n["config"].as<std::string>();
    m->config_file = n["config_file"].as<std::string>();
    // A manifest without `program` was written by mppi_run.
    if (n["program"]) m->program = n["program"].as<std::string>();
    if (n["faults"]) m->faults = n["faults"].as<std::string>();
    if (n["seed"]) m->seed = n["seed"].as<long long>();
    if (n["trials"]) {
      if (!n["trials"].IsSequence()) {
        if (error) *error = fmt::format("{}: trials: expected a list of {{trial, seed}}", path);
        return false;
      }
      for (const auto& t : n["trials"]) {
        if (!t.IsMap() || !t["seed"]) {
          if (error) *error = fmt::format("{}: trials: expected a list of {{trial, seed}}", path);
          return false;
        }
        m->trial_seeds.push_back(t["seed"].as<long long>());
      }
    }
  } catch (const YAML::Exception& ex) {
    if (error) *error = fmt::format("{}:{}:{}: {}", path, ex.mark.line + 1, ex.mark.column + 1, one_line(ex.msg));
    return false;
  }
  return true;
}

}  // namespace mppi::apps
