// The plugin built by out_of_tree.build_plugin (a separate CMake project that
// used find_package(mppi) + mppi_add_plugin) is loaded by path from a YAML
// pipeline, configured through its declared parameters and run.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "mppi/config.hpp"
#include "mppi/cost.hpp"
#include "mppi/dynamics.hpp"
#include "mppi/executive.hpp"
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

namespace {

// A planar robot whose dynamics and cost come from the out-of-tree library
// alone flies closed loop (model_sim) to a goal with a heading.
TEST(OutOfTree, PlanarRobotReachesAGoalPose) {
  const std::string lib = MPPI_OOT_PLANAR;
  const std::string dir = testing::TempDir() + "/oot_planar";
  const std::string yaml =
      "plugin_paths: [" + lib + "]\n"
      "controller: {rollouts: 256, horizon: 30, dt: 0.05, rate: 20, lambda: 0.5, threads: 1, seed: 3,\n"
      "             tail_init: zero, failsafe: nominal, control_cost_scale: 0.0}\n"
      "dynamics: {plugin: oot_planar_robot, params: {max_speed: 1.0, max_turn_rate: 1.5}}\n"
      "sampler: {plugin: gaussian, params: {sigma: [0.5, 0.8]}}\n"
      "costs:\n"
      "  - {name: pose, plugin: oot_goal_pose, params: {position_weight: 4.0, heading_weight: 1.0, blend_distance: 0.3}}\n"
      "transport: {plugin: model_sim}\n"
      "mission: {start: [0, 0, 0], start_yaw: 0, goals: [[2.0, 1.0, 0.0, 1.5708]], goal_tolerance: 0.2,\n"
      "          yaw_tolerance: 0.3, max_speed: 1.0, timeout: 60}\n"
      "reference: {plugin: goal_sequence, params: {yaw_mode: goal}}\n"
      "run: {duration: 60, plots: false, save_maps: false}\n";
  const mppi::PipelineConfig cfg = mppi::parse_pipeline(yaml, "planar.yaml");
  mppi::ExecutiveOptions eo;
  eo.output_dir = dir;
  eo.quiet = true;
  eo.handle_signals = false;
  std::string err;
  auto exec = mppi::Executive::create(cfg, eo, &err);
  ASSERT_TRUE(exec) << err;
  const mppi::RunResult r = exec->run();
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.stop_reason, "model_sim: last goal reached") << "within 0.2 m and 0.3 rad of (2, 1, 90 deg)";
  double t = -1;
  for (const auto& m : r.metrics)
    if (m.key == "time_s") t = m.value;
  EXPECT_GT(t, 1.0);
  EXPECT_LT(t, 30.0);
  // The last row of model_sim's trajectory.csv (t, x, y, heading, ...) is the state one control
  // step (0.05 s) before the goal pose was reached: within the tolerances plus one step's motion
  // (1 m/s and 1.5 rad/s at most).
  const std::string traj = slurp(dir + "/trajectory.csv");
  const auto last = traj.rfind('\n', traj.size() - 2);
  double tt = 0, x = 0, y = 0, h = 0;
  ASSERT_EQ(std::sscanf(traj.c_str() + last + 1, "%lf,%lf,%lf,%lf", &tt, &x, &y, &h), 4) << traj.substr(last);
  EXPECT_LT(std::hypot(x - 2.0, y - 1.0), 0.2 + 0.05);
  EXPECT_LT(std::fabs(std::remainder(h - 1.5708, 2 * M_PI)), 0.3 + 0.075);
}

TEST(OutOfTree, PlanarStateWithoutAHeadingNameIsALoadError) {
  // The pose rule reads x, y and `heading`; a state the rule cannot read names its elements.
  mppi::VectorSpec s;
  s.elements = {{"x", "m", ""}, {"y", "m", ""}, {"angle", "rad", ""}};
  mppi::PoseLayout l;
  std::string err;
  EXPECT_FALSE(mppi::resolve_pose_layout(s, &l, &err));
  EXPECT_NE(err.find("[x, y, angle]"), std::string::npos) << err;
  s.elements[2].name = "heading";
  ASSERT_TRUE(mppi::resolve_pose_layout(s, &l, &err)) << err;
  EXPECT_EQ(l.yaw, 2);
  EXPECT_EQ(l.z, -1);
}

}  // namespace
