// The plugin built by out_of_tree.build_plugin (a separate CMake project that
// used find_package(mppi) + mppi_add_plugin) is loaded by path from a YAML
// pipeline, configured through its declared parameters and run.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "mppi/config.hpp"
#include "mppi/cost.hpp"
#include "mppi/registry.hpp"
#include "common/registry_options.hpp"

namespace {

const std::string kLib = MPPI_OOT_PLUGIN;

using mppi_test::only_paths;

TEST(OutOfTree, ManifestIsReadFromTheLibrary) {
  mppi::Registry r(only_paths({kLib}));
  EXPECT_TRUE(r.problems().empty()) << r.problems().front();
  const mppi::PluginInfo* info = r.find("oot_linear_cost");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, mppi::PluginKind::kCost);
  EXPECT_EQ(info->version, "0.3.0");
  EXPECT_EQ(info->library, kLib);
  EXPECT_EQ(info->abi_version, mppi::kAbiVersion);
  EXPECT_EQ(info->eigen_max_align, static_cast<std::uint32_t>(EIGEN_MAX_ALIGN_BYTES));
  EXPECT_FALSE(info->has_cuda());
}

TEST(OutOfTree, InstalledIntoLibMppiPluginsAndFoundThroughTheEnvironment) {
  const std::string dir = MPPI_OOT_INSTALLED_DIR;
  ::setenv("MPPI_PLUGIN_PATH", dir.c_str(), 1);
  mppi::RegistryOptions o;
  o.use_build_tree = false;
  o.use_install_prefix = false;
  mppi::Registry r(o);
  ::unsetenv("MPPI_PLUGIN_PATH");
  const mppi::PluginInfo* info = r.find("oot_linear_cost");
  ASSERT_NE(info, nullptr) << "nothing installed in " << dir;
  EXPECT_EQ(info->level, 1);
  EXPECT_EQ(info->library, dir + "/liboot_linear_cost.so");
  std::string err;
  EXPECT_NE(r.create_as<mppi::Cost>("oot_linear_cost", mppi::PluginKind::kCost, &err), nullptr)
      << err;
}

TEST(OutOfTree, LoadedByPathFromAYamlPipelineAndRun) {
  const std::string yaml =
      "plugin_paths: [" + kLib + "]\n"
      "dynamics: {plugin: double_integrator}\n"
      "costs:\n"
      "  - {name: along_x, plugin: oot_linear_cost, weight: 1.0, params: {gain: 2.5}}\n";
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(yaml, "oot.yaml");
  ASSERT_EQ(cfg.plugin_paths.size(), 1u);
  ASSERT_EQ(cfg.costs.size(), 1u);
  EXPECT_EQ(cfg.costs[0].plugin, "oot_linear_cost");

  mppi::RegistryOptions o;
  o.plugin_paths = cfg.plugin_paths;
  o.use_environment = false;
  mppi::Registry r(o);
  ASSERT_NE(r.find("oot_linear_cost"), nullptr);
  EXPECT_EQ(r.find("oot_linear_cost")->level, 0);  // the YAML's plugin_paths come first
  std::string err;
  auto cost = r.create_as<mppi::Cost>(cfg.costs[0].plugin, mppi::PluginKind::kCost, &err);
  ASSERT_NE(cost, nullptr) << err;
  mppi::ParameterDeclarer d;
  cost->declare_parameters(d);
  ASSERT_NE(d.find("gain"), nullptr);
  mppi::apply_parameters(cfg.costs[0], d);  // validates, then writes gain = 2.5
  mppi::InitContext ctx;
  ctx.instance = cfg.costs[0].key_path;
  ASSERT_TRUE(cost->init(ctx, &err)) << err;

  mppi::Reference ref;
  ref.goal.position = {1.0, 0.0, 0.0};
  cost->set_reference(ref);
  // Two steps, three lanes, nx = 1: out = 2.5 * |x - 1|.
  const float x[6] = {0.f, 1.f, 3.f, -1.f, 1.5f, 1.f};
  const float u[6] = {};
  float out[6] = {-1, -1, -1, -1, -1, -1};
  mppi::BatchView<const float> xv{x, 2, 1, 3, 3};
  mppi::BatchView<const float> uv{u, 2, 1, 3, 3};
  cost->running_cost(xv, uv, out, 3);
  const float want[6] = {2.5f, 0.f, 5.f, 5.f, 1.25f, 0.f};
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(out[i], want[i]) << i;
}

TEST(OutOfTree, ParameterOutOfItsDeclaredRangeIsRefusedByTheCore) {
  const std::string yaml =
      "plugin_paths: [" + kLib + "]\n"
      "dynamics: {plugin: double_integrator}\n"
      "costs:\n"
      "  - {plugin: oot_linear_cost, params: {gain: -1}}\n";
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(yaml, "oot.yaml");
  mppi::Registry r(only_paths(cfg.plugin_paths));
  std::string err;
  auto cost = r.create_as<mppi::Cost>("oot_linear_cost", mppi::PluginKind::kCost, &err);
  ASSERT_NE(cost, nullptr) << err;
  mppi::ParameterDeclarer d;
  cost->declare_parameters(d);
  try {
    mppi::apply_parameters(cfg.costs[0], d);
    FAIL() << "gain -1 accepted";
  } catch (const mppi::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("oot.yaml:4:", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("gain"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace {

std::string slurp(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  std::string s;
  if (!f) return s;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

// docs/plugins.md prints this project as its complete example: keep them equal.
TEST(OutOfTree, TheDocumentedExampleIsTheTestedOne) {
  const std::string root = MPPI_TEST_SOURCE_DIR;
  const std::string doc = slurp(root + "/docs/plugins.md");
  ASSERT_FALSE(doc.empty());
  const std::string source = slurp(root + "/tests/out_of_tree/project/linear_cost.cpp");
  ASSERT_FALSE(source.empty());
  EXPECT_NE(doc.find("```cpp\n" + source + "```"), std::string::npos)
      << "docs/plugins.md section 1 differs from tests/out_of_tree/project/linear_cost.cpp";
  std::string cmake = slurp(root + "/tests/out_of_tree/project/CMakeLists.txt");
  cmake = cmake.substr(cmake.find('\n') + 1);  // without the comment line
  EXPECT_NE(doc.find("```cmake\n" + cmake + "```"), std::string::npos)
      << "docs/plugins.md section 1 differs from tests/out_of_tree/project/CMakeLists.txt";
}

}  // namespace
