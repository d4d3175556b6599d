// Small helpers shared by the map tests.
#pragma once

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

namespace maps_test {

/// A path in the build tree unique to this process.
inline std::string temp_path(const std::string& name) {
  return std::string(MPPI_TEST_BINARY_DIR) + "/tests/maps_" + std::to_string(::getpid()) + "_" + name;
}

inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
}

}  // namespace maps_test

#include <gtest/gtest.h>

#include "mppi/parameters.hpp"

namespace maps_test {

/// Sets a declared parameter the way the core does: validate, then assign.
inline ::testing::AssertionResult set_param(mppi::ParameterDeclarer& d, const std::string& name,
                                            const mppi::ParamValue& v) {
  const mppi::ParamSpec* s = d.find(name);
  if (!s) return ::testing::AssertionFailure() << "no parameter " << name;
  std::string err;
  if (!s->IsValid(v, &err)) return ::testing::AssertionFailure() << name << ": " << err;
  s->assign(v);
  return ::testing::AssertionSuccess();
}

}  // namespace maps_test
