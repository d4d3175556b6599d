// node_tools.hpp - running the official JavaScript readers of tests/node
// (@mcap/core, @foxglove/ws-protocol) from a test. Tests skip visibly when
// node or tests/node/node_modules (scripts/bootstrap.sh deps) is missing.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace mppi_test {

inline std::string node_dir() { return std::string(MPPI_TEST_SOURCE_DIR) + "/tests/node"; }

/// "" when the node tools can run, else why not (for GTEST_SKIP).
inline std::string node_missing() {
  if (std::system("command -v node >/dev/null 2>&1") != 0) return "node is not installed (scripts/bootstrap.sh deps)";
  for (const char* p : {"@mcap/core", "@foxglove/ws-protocol", "@foxglove/rosmsg2-serialization", "fzstd", "ws"})
    if (!std::filesystem::exists(node_dir() + "/node_modules/" + p))
      return std::string("tests/node/node_modules/") + p + " is missing (scripts/bootstrap.sh deps)";
  return "";
}

struct NodeResult {
  int code = -1;
  std::string out;  ///< stdout
};

/// Runs `node tests/node/<script> <args>` (args already shell-quoted), stderr into `err_file`.
inline NodeResult run_node(const std::string& script, const std::string& args, const std::string& err_file) {
  const std::string cmd = "node '" + node_dir() + "/" + script + "' " + args + " 2>'" + err_file + "'";
  NodeResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 65536> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

}  // namespace mppi_test
