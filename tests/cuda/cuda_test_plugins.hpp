// cuda_test_plugins.hpp - the build tree's plugins for the gtest CUDA tests:
// one registry per test binary, and make_plugin() that fails the test with
// the reason when it returns null. (cuda_bench uses cuda_test_util.hpp
// without gtest.)
#pragma once

#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "common/registry_options.hpp"
#include "cuda_test_util.hpp"

namespace mppi_cuda_test {

/// The plugins of this build tree: one registry for the whole test binary.
inline mppi::Registry& build_registry() {
  static mppi::Registry reg(mppi_test::only_paths({exe_dir() + "/../lib/mppi/plugins"}));
  return reg;
}

/// make_plugin() from build_registry(); a null result fails the test with the reason.
template <class T>
std::shared_ptr<T> make_checked(const std::string& name, mppi::PluginKind kind, const Params& params,
                                mppi::InitContext ctx, const std::string& instance) {
  std::string err;
  auto p = make_plugin<T>(build_registry(), name, kind, params, ctx, instance, &err);
  EXPECT_NE(p, nullptr) << err;
  return p;
}

}  // namespace mppi_cuda_test
