// The pipeline loader: every bad-input file gives its exact one-line error;
// good files give the documented values, defaults and overrides.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "mppi/config.hpp"

namespace {

const std::string kData = std::string(MPPI_TEST_SOURCE_DIR) + "/tests/data/config";
const std::string kErrors = kData + "/errors";

// Loads a file that must fail; returns the error.
mppi::ConfigError load_error(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    mppi::load_pipeline(path, overrides);
  } catch (const mppi::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << path << " loaded without an error";
  return mppi::ConfigError({}, "", "");
}

mppi::ConfigError parse_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    mppi::parse_pipeline(text, "inline.yaml", overrides);
  } catch (const mppi::ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "parsed without an error:\n" << text;
  return mppi::ConfigError({}, "", "");
}

struct ErrorCase {
  const char* file;
  int line, column;
  const char* key_path;
  const char* cause;
};

class BadFile : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(BadFile, ReportsFileLineColumnKeyAndCause) {
  const ErrorCase& c = GetParam();
  const std::string path = kErrors + "/" + c.file;
  const mppi::ConfigError e = load_error(path);
  EXPECT_EQ(e.mark().file, path);
  EXPECT_EQ(e.mark().line, c.line);
  EXPECT_EQ(e.mark().column, c.column);
  EXPECT_EQ(e.key_path(), c.key_path);
  EXPECT_EQ(e.cause(), c.cause);
  std::string expected = path + ":" + std::to_string(c.line) + ":" + std::to_string(c.column) + ": ";
  if (*c.key_path) expected += std::string(c.key_path) + ": ";
  EXPECT_EQ(std::string(e.what()), expected + c.cause);
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
}

const ErrorCase kCases[] = {
    {"unknown_top_key.yaml", 5, 1, "controler", "unknown key 'controler'; did you mean 'controller'?"},
    {"duplicate_key.yaml", 8, 3, "controller.rollouts",
     "duplicate key 'rollouts' (first defined at line 6); remove one of them"},
    {"wrong_type.yaml", 6, 7, "controller.dt", "expected double, got string 'abc'"},
    {"out_of_range.yaml", 6, 7, "controller.dt", "value 0 is out of range [1e-05, 10]"},
    {"int_expected.yaml", 6, 13, "controller.rollouts", "expected int, got double 2.5"},
    {"bad_choice.yaml", 6, 12, "controller.backend", "'gpu' is not one of {cpu, cuda, auto}"},
    {"missing_dynamics.yaml", 1, 1, "dynamics",
     "missing required key 'dynamics' ({plugin: NAME, params: {...}}: the prediction model)"},
    {"empty.yaml", 1, 1, "dynamics",
     "missing required key 'dynamics' ({plugin: NAME, params: {...}}: the prediction model)"},
    {"missing_plugin.yaml", 1, 1, "dynamics",
     "missing required key 'plugin' (string: plugin name as listed by mppi_plugins)"},
    {"unknown_cost_key.yaml", 5, 5, "costs[0].weigth", "unknown key 'weigth'; did you mean 'weight'?"},
    {"duplicate_cost_name.yaml", 5, 5, "costs[1]",
     "duplicate cost name 'quadratic_goal' (first at line 4); give each cost a distinct 'name'"},
    {"unterminated_quote.yaml", 2, 11, "dynamics.plugin",
     "unterminated quoted string (no closing \" before the end of the file); add the closing quote"},
    {"unterminated_quote_eof.yaml", 6, 11, "run.output",
     "unterminated quoted string (no closing \" before the end of the file); add the closing quote"},
    {"syntax_flow.yaml", 4, 1, "costs[1]",
     "YAML syntax error: end of sequence flow not found; a closing ']' is missing"},
    {"syntax_indent.yaml", 3, 9, "dynamics",
     "YAML syntax error: illegal map value; check the indentation, and quote values that contain ': '"},
    {"goal_size.yaml", 6, 22, "mission.goals[1]", "expected [x, y], [x, y, z] or [x, y, z, yaw], got 1 values"},
    {"mission_no_goals.yaml", 5, 1, "mission",
     "missing required key 'goals' (matrix (list of lists of double): goal poses in order: [x, y] (planar, "
     "z = 0), [x, y, z] or [x, y, z, yaw])"},
    {"empty_costs.yaml", 3, 8, "costs", "at least one cost is required"},
    {"not_a_mapping.yaml", 1, 1, "",
     "expected a mapping of sections (controller, dynamics, costs, ...) at the top level, got list"},
    {"two_documents.yaml", 5, 1, "", "a second YAML document ('---') is not supported; keep one document per file"},
};

INSTANTIATE_TEST_SUITE_P(Config, BadFile, ::testing::ValuesIn(kCases), [](const auto& info) {
  std::string n = info.param.file;
  return n.substr(0, n.find('.'));
});

TEST(Config, MissingPluginPathNamesTheResolvedFolder) {
  const std::string path = kErrors + "/missing_plugin_path.yaml";
  const mppi::ConfigError e = load_error(path);
  EXPECT_EQ(e.mark().line, 5);
  EXPECT_EQ(e.mark().column, 16);
  EXPECT_EQ(e.key_path(), "plugin_paths[0]");
  EXPECT_NE(e.cause().find("'" + kErrors + "/does_not_exist' does not exist"), std::string::npos) << e.what();
}

TEST(Config, FileNotFoundAndFolder) {
  const std::string path = kErrors + "/no_such_file.yaml";
  mppi::ConfigError e = load_error(path);
  EXPECT_EQ(std::string(e.what()), path + ": file not found; check the path (relative paths start at the current folder)");
  e = load_error(kErrors);
  EXPECT_EQ(std::string(e.what()), kErrors + ": is a folder, not a pipeline YAML file; give the .yaml file");
}

TEST(Config, FullExampleParses) {
  const mppi::PipelineConfig c = mppi::load_pipeline(kData + "/full.yaml");
  EXPECT_EQ(c.file, kData + "/full.yaml");
  EXPECT_EQ(c.dir, kData);
  ASSERT_EQ(c.plugin_paths.size(), 1u);
  EXPECT_EQ(c.plugin_paths[0], kData + "/plugins");
  EXPECT_EQ(c.controller.backend, mppi::BackendChoice::kCpu);
  EXPECT_EQ(c.controller.rollouts, 2700);
  EXPECT_EQ(c.controller.horizon, 150);
  EXPECT_DOUBLE_EQ(c.controller.dt, 0.02);
  EXPECT_DOUBLE_EQ(c.controller.rate, 50.0);
  EXPECT_EQ(c.controller.seed, 7);
  EXPECT_EQ(c.dynamics.plugin, "quadrotor");
  EXPECT_EQ(c.dynamics.role, "dynamics");
  EXPECT_EQ(c.dynamics.key_path, "dynamics");
  EXPECT_EQ(c.dynamics.mark.line, 14);
  ASSERT_NE(c.dynamics.params, nullptr);
  EXPECT_EQ(c.sampler.plugin, "gaussian");
  EXPECT_EQ(c.smoother.plugin, "savitzky_golay");
  ASSERT_EQ(c.costs.size(), 2u);
  EXPECT_EQ(c.costs[0].name, "navigation");
  EXPECT_EQ(c.costs[0].plugin, "quadrotor_navigation");
  EXPECT_EQ(c.costs[0].key_path, "costs.navigation");
  EXPECT_EQ(c.costs[0].role, "cost");
  EXPECT_DOUBLE_EQ(c.costs[0].weight, 1.0);
  EXPECT_EQ(c.costs[0].mark.line, 27);
  EXPECT_EQ(c.costs[0].mark.column, 5);
  EXPECT_EQ(c.costs[1].name, "control_effort");  // default name = plugin
  EXPECT_EQ(c.costs[1].key_path, "costs.control_effort");
  EXPECT_DOUBLE_EQ(c.costs[1].weight, 0.5);
  EXPECT_EQ(c.costs[1].params, nullptr);
  EXPECT_TRUE(c.world.present);
  EXPECT_EQ(c.world.plugin, "forest");
  EXPECT_TRUE(c.map.present);
  EXPECT_EQ(c.map.plugin, "fov_observer");
  EXPECT_EQ(c.transport.plugin, "simulator");
  ASSERT_TRUE(c.has_mission);
  ASSERT_EQ(c.mission.goals.size(), 4u);
  EXPECT_DOUBLE_EQ(c.mission.goals[0].position[0], 23);
  EXPECT_DOUBLE_EQ(c.mission.goals[0].position[1], 38);
  EXPECT_DOUBLE_EQ(c.mission.goals[0].position[2], 1.5);
  EXPECT_DOUBLE_EQ(c.mission.goals[3].position[2], 5);
  EXPECT_FALSE(c.mission.goals[0].has_yaw);
  EXPECT_DOUBLE_EQ(c.mission.max_speed, 1.5);
  EXPECT_EQ(c.reference.plugin, "goal_sequence");
  EXPECT_TRUE(c.reference.params != nullptr) << "land and landed_tolerance are the provider's";
  EXPECT_EQ(c.run.output, "out/run 1");
  EXPECT_FALSE(c.run.plots);
  EXPECT_TRUE(c.run.save_maps);
  EXPECT_DOUBLE_EQ(c.run.map_snapshot_period, 2.5);
  EXPECT_EQ(c.run.log_level, "warn");
}

TEST(Config, DefaultsForMissingSections) {
  const mppi::PipelineConfig c = mppi::load_pipeline(kData + "/minimal.yaml");
  const mppi::ControllerSettings d;
  EXPECT_EQ(c.controller.rollouts, d.rollouts);
  EXPECT_EQ(c.controller.horizon, d.horizon);
  EXPECT_EQ(c.controller.backend, d.backend);
  EXPECT_EQ(c.dynamics.plugin, "double_integrator");
  EXPECT_EQ(c.dynamics.params, nullptr);
  EXPECT_EQ(c.sampler.plugin, "gaussian");
  EXPECT_EQ(c.smoother.plugin, "none");
  EXPECT_EQ(c.transport.plugin, "model_sim");
  EXPECT_TRUE(c.sampler.present);
  EXPECT_EQ(c.sampler.mark.str(), kData + "/minimal.yaml");  // defaulted: no line
  EXPECT_EQ(c.sampler.key_path, "sampler");
  EXPECT_FALSE(c.world.present);
  EXPECT_FALSE(c.map.present);
  EXPECT_FALSE(c.has_mission);
  EXPECT_TRUE(c.plugin_paths.empty());
  EXPECT_DOUBLE_EQ(c.run.duration, 0.0);
  EXPECT_TRUE(c.run.plots);
  EXPECT_EQ(c.run.log_level, "info");
  ASSERT_EQ(c.costs.size(), 1u);
  EXPECT_EQ(c.costs[0].name, "quadratic_goal");
  EXPECT_DOUBLE_EQ(c.costs[0].weight, 1.0);
}

const char* kInline = R"(controller:
  rollouts: 64
dynamics:
  plugin: double_integrator
  params: {nx: 2}
costs:
  - name: goal
    plugin: quadratic_goal
    params:
      w: 1.0
  - name: effort
    plugin: quadratic_goal
mission:
  goals: [[1, 2, 3]]
)";

TEST(Config, OverridesByNameIndexAndPath) {
  const mppi::PipelineConfig c = mppi::parse_pipeline(
      kInline, "inline.yaml",
      {"controller.rollouts=128", "costs.goal.params.w=3", "costs.1.weight=2", "costs.effort.params.q=[1, 2]",
       "mission.goals=[[4, 5, 6], [7, 8, 9]]", "run.output=out dir", "smoother.plugin=savitzky_golay",
       "controller.dt=0.01"});
  EXPECT_EQ(c.controller.rollouts, 128);
  EXPECT_DOUBLE_EQ(c.controller.dt, 0.01);
  EXPECT_DOUBLE_EQ(c.costs[1].weight, 2.0);
  EXPECT_DOUBLE_EQ(c.costs[0].weight, 1.0);
  ASSERT_NE(c.costs[1].params, nullptr);  // created by the override
  ASSERT_EQ(c.mission.goals.size(), 2u);
  EXPECT_DOUBLE_EQ(c.mission.goals[1].position[2], 9);
  EXPECT_EQ(c.run.output, "out dir");
  EXPECT_EQ(c.smoother.plugin, "savitzky_golay");
  // The effective configuration carries the overrides.
  EXPECT_NE(c.effective_yaml.find("rollouts: 128"), std::string::npos) << c.effective_yaml;
  EXPECT_NE(c.effective_json.find("\"w\": 3"), std::string::npos) << c.effective_json;
  EXPECT_NE(c.effective_json.find("\"q\": ["), std::string::npos) << c.effective_json;

  // Parameter values reach apply_parameters.
  double w = 0;
  std::vector<double> q;
  mppi::ParameterDeclarer p;
  p.add("w", &w, 0.0);
  p.add("q", &q, {});
  mppi::apply_parameters(c.costs[0], p);
  EXPECT_DOUBLE_EQ(w, 3.0);
  mppi::ParameterDeclarer p2;
  p2.add("w", &w, 0.5);
  p2.add("q", &q, {});
  mppi::apply_parameters(c.costs[1], p2);
  EXPECT_DOUBLE_EQ(w, 0.5);
  EXPECT_EQ(q, (std::vector<double>{1, 2}));
}

TEST(Config, OverridesDoNotLeakIntoAliasedNodes) {
  const char* text = R"(dynamics: &d
  plugin: double_integrator
  params: {nx: 2}
costs:
  - plugin: quadratic_goal
world: *d
)";
  const mppi::PipelineConfig c = mppi::parse_pipeline(text, "inline.yaml", {"dynamics.params.nx=3"});
  EXPECT_EQ(c.world.plugin, "double_integrator");
  EXPECT_NE(c.effective_yaml.find("nx: 3"), std::string::npos);
  EXPECT_NE(c.effective_yaml.find("nx: 2"), std::string::npos) << c.effective_yaml;
}

TEST(Config, OverrideErrors) {
  mppi::ConfigError e = parse_error(kInline, {"controller.rolouts=5"});
  EXPECT_EQ(std::string(e.what()),
            "--set controller.rolouts: controller.rolouts: unknown key 'rolouts'; did you mean 'rollouts'?");
  EXPECT_EQ(e.mark().file, "--set controller.rolouts");
  e = parse_error(kInline, {"costs.gaol.weight=2"});
  EXPECT_EQ(std::string(e.what()),
            "--set costs.gaol.weight: costs.gaol: no cost named 'gaol' (costs: goal, effort; or use an index 0..1); "
            "did you mean 'goal'?");
  e = parse_error(kInline, {"controller.rollouts=abc"});
  EXPECT_EQ(std::string(e.what()), "--set controller.rollouts: controller.rollouts: expected int, got string 'abc'");
  e = parse_error(kInline, {"controller.rollouts"});
  EXPECT_EQ(e.cause(),
            "expected KEY.PATH=VALUE, e.g. --set controller.rollouts=1000 or --set costs.navigation.weight=2");
  e = parse_error(kInline, {"controller..rollouts=1"});
  EXPECT_EQ(e.cause(), "empty key in the path (two dots, or a leading or trailing dot)");
  e = parse_error(kInline, {"controller.rollouts.x=1"});
  EXPECT_EQ(e.cause(), "cannot set 'controller.rollouts.x': 'controller.rollouts' holds int 64, not a mapping");
  // Unknown plugin parameters are judged by apply_parameters, with the --set mark.
  const mppi::PipelineConfig c = mppi::parse_pipeline(kInline, "inline.yaml", {"costs.goal.params.w_gaol=1"});
  double w = 0;
  mppi::ParameterDeclarer p;
  p.add("w", &w, 0.0);
  p.add("w_goal", &w, 0.0);
  try {
    mppi::apply_parameters(c.costs[0], p);
    ADD_FAILURE() << "unknown parameter accepted";
  } catch (const mppi::ConfigError& pe) {
    EXPECT_EQ(std::string(pe.what()),
              "--set costs.goal.params.w_gaol: costs.goal.params.w_gaol: unknown key 'w_gaol' for plugin "
              "'quadratic_goal'; did you mean 'w_goal'?");
  }
  e = parse_error(kInline, {"mission.goals=[[1, 2]"});
  EXPECT_EQ(e.mark().file, "--set mission.goals");
  EXPECT_NE(e.cause().find("YAML syntax error"), std::string::npos);
  e = parse_error(kInline, {"costs.5.weight=1"});
  EXPECT_EQ(e.key_path(), "costs.5");
}

TEST(Config, EffectiveYamlAndJsonRoundTrip) {
  const mppi::PipelineConfig a = mppi::load_pipeline(kData + "/full.yaml", {"costs.navigation.params.w_goal=3"});
  // JSON is YAML too: both texts load again and give the same configuration.
  const std::string dir = kData + "/";
  const mppi::PipelineConfig from_yaml = mppi::parse_pipeline(a.effective_yaml, dir + "effective.yaml");
  const mppi::PipelineConfig from_json = mppi::parse_pipeline(a.effective_json, dir + "effective.json");
  EXPECT_EQ(from_yaml.effective_json, a.effective_json);
  EXPECT_EQ(from_json.effective_json, a.effective_json);
  EXPECT_EQ(from_yaml.effective_yaml, a.effective_yaml);
  EXPECT_EQ(from_json.costs[0].name, "navigation");
  EXPECT_EQ(from_json.run.output, "out/run 1");
  EXPECT_EQ(from_json.mission.goals.size(), 4u);
  EXPECT_EQ(from_json.plugin_paths, a.plugin_paths);
  EXPECT_NE(a.effective_json.find("\"w_goal\": 3"), std::string::npos);
  // Quoted strings stay strings: "1" must not turn into a number on the way.
  const mppi::PipelineConfig q = mppi::parse_pipeline(
      "dynamics: {plugin: d, params: {s: \"1\", n: 1, b: 'true', t: true}}\ncosts: [{plugin: c}]\n", "q.yaml");
  EXPECT_NE(q.effective_json.find("\"s\": \"1\""), std::string::npos) << q.effective_json;
  EXPECT_NE(q.effective_json.find("\"n\": 1"), std::string::npos);
  EXPECT_NE(q.effective_json.find("\"b\": \"true\""), std::string::npos);
  EXPECT_NE(q.effective_json.find("\"t\": true"), std::string::npos);
  const mppi::PipelineConfig q2 = mppi::parse_pipeline(q.effective_yaml, "q.yaml");
  EXPECT_EQ(q2.effective_json, q.effective_json);
}

TEST(Config, CostNamesAndWeights) {
  mppi::ConfigError e = parse_error("dynamics: {plugin: d}\ncosts:\n  - {plugin: c, name: a.b}\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:3:23: costs[0]: cost name 'a.b' must not contain '.' nor be a number (names address "
            "costs in --set)");
  e = parse_error("dynamics: {plugin: d}\ncosts:\n  - {plugin: c, weight: -1}\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:25: costs[0].weight: value -1 is out of range [0, inf)");
  e = parse_error("dynamics: {plugin: d}\ncosts:\n  - plugin: c\n    name: x\n  - plugin: e\n    name: x\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:6:11: costs[1]: duplicate cost name 'x' (first at line 3); give each cost a distinct 'name'");
  e = parse_error("dynamics: {plugin: d}\ncosts:\n  - c\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:3:5: costs[0]: expected a mapping {name: N, plugin: P, weight: W, params: {...}}, got "
            "string 'c'");
  e = parse_error("dynamics: {plugin: d}\ncosts: {plugin: c}\n");
  EXPECT_EQ(e.key_path(), "costs");
  EXPECT_EQ(e.mark().line, 2);
  EXPECT_EQ(e.mark().column, 8);
  e = parse_error("dynamics: {plugin: d, params: [1]}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:1:31: dynamics.params: expected a mapping of parameters, got list");
  e = parse_error("dynamics: {plugin: d, param: {}}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:1:23: dynamics.param: unknown key 'param'; did you mean 'params'?");
  e = parse_error("dynamics: {plugin: d, mass: 1}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:1:23: dynamics.mass: unknown key 'mass'; an instance takes plugin and params (plugin "
            "parameters go under 'params:')");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c, w_goal: 1}]\n");
  EXPECT_EQ(e.cause(),
            "unknown key 'w_goal'; a cost takes plugin, name, weight and params (plugin parameters go under "
            "'params:')");
  e = parse_error("dynamics: {plugin: ''}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:1:20: dynamics.plugin: the plugin name is empty");
}

TEST(Config, PluginPathsResolveAgainstTheYamlFolder) {
  const std::string file = kData + "/sub/../inline.yaml";
  mppi::PipelineConfig c =
      mppi::parse_pipeline("plugin_paths: plugins\ndynamics: {plugin: d}\ncosts: [{plugin: c}]\n", file);
  ASSERT_EQ(c.plugin_paths.size(), 1u);
  EXPECT_EQ(c.plugin_paths[0], kData + "/plugins");
  EXPECT_EQ(c.dir, kData);
  c = mppi::parse_pipeline("plugin_paths: [" + kData + "/plugins/.keep]\ndynamics: {plugin: d}\ncosts: [{plugin: c}]\n",
                           "/nowhere/x.yaml");
  EXPECT_EQ(c.plugin_paths[0], kData + "/plugins/.keep");
}

TEST(Config, MissionValuesAndChecks) {
  const mppi::PipelineConfig c = mppi::parse_pipeline(
      "dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission:\n  start: [1, 2, 0.5]\n  start_yaw: 0.5\n"
      "  goals: [[1, 2, 3, 0], [4, 5, 0, 0], [6, 7, 8, 1.5]]\n  yaw_tolerance: 0.1\n",
      "m.yaml");
  const mppi::PipelineConfig planar = mppi::parse_pipeline(
      "dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[4, 5]]}\n", "p.yaml");
  EXPECT_DOUBLE_EQ(planar.mission.goals[0].position[2], 0.0) << "a planar goal [x, y] has z = 0";
  EXPECT_FALSE(planar.mission.goals[0].has_yaw);
  EXPECT_TRUE(c.has_mission);
  EXPECT_DOUBLE_EQ(c.mission.start_position[2], 0.5);
  EXPECT_DOUBLE_EQ(c.mission.start_yaw, 0.5);
  ASSERT_EQ(c.mission.goals.size(), 3u);
  EXPECT_DOUBLE_EQ(c.mission.goals[1].position[2], 0.0);
  EXPECT_TRUE(c.mission.goals[2].has_yaw);
  EXPECT_DOUBLE_EQ(c.mission.goals[2].yaw, 1.5);
  EXPECT_DOUBLE_EQ(c.mission.yaw_tolerance, 0.1);
  EXPECT_EQ(c.reference.plugin, "goal_sequence") << "a mission without a reference: section is a goal sequence";
  EXPECT_DOUBLE_EQ(c.mission.timeout, mppi::MissionSpec{}.timeout);
  mppi::ConfigError e =
      parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[1, 2, 3]], start: [1, 2]}\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:38: mission.start: expected 3 elements, got 2");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[1, 2, 3]], max_speed: .inf}\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:42: mission.max_speed: value must be finite, got inf");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[1, x, 3]]}\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:23: mission.goals[0][1]: expected double, got string 'x'");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[1, 2, 3]], land: true}\n");
  EXPECT_NE(std::string(e.what()).find("mission.land: unknown key 'land'"), std::string::npos) << e.what();
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: {goals: [[1, 2, 3, 4, 5]]}\n");
  EXPECT_NE(std::string(e.what()).find("mission.goals[0]: expected [x, y], [x, y, z] or [x, y, z, yaw], got 5"),
            std::string::npos) << e.what();
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nmission: [1]\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:10: mission: expected a mapping, got list");
}

TEST(Config, ControllerCrossChecksAndRun) {
  mppi::ConfigError e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nrun: {log_level: verbose}\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:3:18: run.log_level: 'verbose' is not one of {debug, info, warn, error}");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\nrun: {duraton: 3}\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:3:7: run.duraton: unknown key 'duraton'; did you mean 'duration'?");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\ncontroller: {rollouts: 99999999999}\n");
  EXPECT_EQ(e.key_path(), "controller.rollouts");
  EXPECT_NE(e.cause().find("out of range"), std::string::npos) << e.what();
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\ncontroller: {seed: 123456789012345678901234}\n");
  EXPECT_EQ(e.cause(), "expected int, got integer 123456789012345678901234 (too large)");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\ncontroller: {cuda_fusion: always}\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:3:27: controller.cuda_fusion: 'always' is not one of {auto, on, off}");
}

TEST(Config, CoreSectionSpecsDescribeEveryField) {
  const auto ctrl = mppi::core_section_specs("controller");
  ASSERT_FALSE(ctrl.empty());
  bool found = false;
  for (const auto& s : ctrl) {
    EXPECT_FALSE(s.assign);
    if (s.name == "rollouts") {
      found = true;
      EXPECT_EQ(std::get<std::int64_t>(s.default_value), 2700);
    }
  }
  EXPECT_TRUE(found);
  const auto mission = mppi::core_section_specs("mission");
  bool goals_required = false;
  for (const auto& s : mission) if (s.name == "goals") goals_required = s.required;
  EXPECT_TRUE(goals_required);
  EXPECT_EQ(mppi::core_section_specs("run").size(), 7u);
  EXPECT_TRUE(mppi::core_section_specs("nothing").empty());
}

TEST(Config, NearestMatch) {
  const std::vector<std::string> c = {"rollouts", "horizon", "dt", "rate", "lambda", "nu"};
  EXPECT_EQ(mppi::nearest_match("rolouts", c), "rollouts");
  EXPECT_EQ(mppi::nearest_match("Horizon", c), "horizon");
  EXPECT_EQ(mppi::nearest_match("lamda", c), "lambda");
  EXPECT_EQ(mppi::nearest_match("ratee", c), "rate");
  EXPECT_EQ(mppi::nearest_match("xyzzy", c), "");
  EXPECT_EQ(mppi::nearest_match("", c), "");
  EXPECT_EQ(mppi::nearest_match("ab", c), "");         // "dt"/"nu" are 2 edits away: everything differs
  EXPECT_EQ(mppi::nearest_match("quad", {"quadrotor", "unicycle"}), "quadrotor");  // prefix
  EXPECT_EQ(mppi::nearest_match("quadrotor_navigaton", {"quadrotor_navigation", "quadratic_goal"}),
            "quadrotor_navigation");
  EXPECT_EQ(mppi::nearest_match("x", {}), "");
  EXPECT_EQ(mppi::nearest_match("a", {"map", "run"}), "");
  EXPECT_EQ(mppi::nearest_match("dx", {"dt"}), "dt");
}

}  // namespace

namespace {

TEST(Config, EveryShippedConfigLoads) {
  const std::filesystem::path dir = std::filesystem::path(MPPI_TEST_SOURCE_DIR) / "config";
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no config/ folder";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    try {
      const mppi::PipelineConfig c = mppi::load_pipeline(e.path().string());
      EXPECT_FALSE(c.dynamics.plugin.empty()) << e.path();
      EXPECT_FALSE(c.costs.empty()) << e.path();
      // and its effective configuration loads again to the same thing
      const mppi::PipelineConfig again = mppi::parse_pipeline(c.effective_yaml, e.path().string());
      EXPECT_EQ(again.effective_json, c.effective_json) << e.path();
    } catch (const mppi::ConfigError& err) {
      ADD_FAILURE() << err.what();
    }
  }
  EXPECT_GT(n, 0);
}

TEST(Config, RejectsInvalidUtf8AndControlCharactersInKeys) {
  mppi::ConfigError e = parse_error("dynamics: {plugin: \"d\xff\"}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()), "inline.yaml:1:20: dynamics.plugin: text is not valid UTF-8; save the file as UTF-8");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\n\"a\\x01\": 1\n");
  EXPECT_EQ(e.cause(), "a key contains control characters; keys must be plain names");
  // Control characters in values (a NUL, a lone CR) would not survive the effective YAML
  // (fuzz_config found a CR that came back as a line break): one line, with the position.
  e = parse_error("dynamics: {plugin: \"d\\0x\"}\ncosts: [{plugin: c}]\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:1:20: dynamics.plugin: a value contains the control character 0x00; remove it");
  e = parse_error("dynamics: {plugin: d}\ncosts: [{plugin: \"c\\r\"}]\n");
  EXPECT_EQ(e.cause(), "a value contains the control character 0x0D; remove it");
  // Tabs and line feeds (block scalars) stay allowed, and CRLF files parse.
  const mppi::PipelineConfig crlf =
      mppi::parse_pipeline("dynamics: {plugin: d}\r\ncosts:\r\n  - {plugin: c, name: \"a\\tb\"}\r\n", "crlf.yaml");
  EXPECT_EQ(crlf.costs[0].name, "a\tb");
  EXPECT_EQ(crlf.dynamics.plugin, "d");
  // Valid multi-byte text is fine.
  const mppi::PipelineConfig c =
      mppi::parse_pipeline("dynamics: {plugin: d}\ncosts: [{plugin: c, name: \xc3\xa9t\xc3\xa9}]\n", "u.yaml");
  EXPECT_EQ(c.costs[0].name, "\xc3\xa9t\xc3\xa9");
}

}  // namespace

namespace {

TEST(Config, DocumentationListsEveryCoreKey) {
  const std::string path = std::string(MPPI_TEST_SOURCE_DIR) + "/docs/configuration.md";
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* section : {"controller", "mission", "run"}) {
    const std::size_t at = doc.find(std::string("### `") + section + ":`");
    ASSERT_NE(at, std::string::npos) << "no table for " << section;
    for (const auto& s : mppi::core_section_specs(section)) {
      EXPECT_NE(doc.find("| `" + s.name + "` |", at), std::string::npos)
          << section << "." << s.name << " is missing from docs/configuration.md "
          << "(regenerate the tables with build/tests/mppi_config_doc_tables)";
    }
  }
}

}  // namespace

namespace {

// The enum-valued controller settings read their YAML spellings; the CUDA
// backend's switches are plain settings.
TEST(Config, ControllerEnumsAndCudaSwitchesParse) {
  const mppi::PipelineConfig c = mppi::parse_pipeline(
      "dynamics: {plugin: d}\ncosts: [{plugin: c}]\n"
      "controller: {backend: cuda, noise_convention: williams, weighting: cost_to_go, tail_init: repeat,\n"
      "             cuda_fusion: off, cuda_graph: false, cuda_presample: false, cuda_stage_events: true,\n"
      "             reference_path_capacity: 16}\n",
      "inline.yaml");
  EXPECT_EQ(c.controller.backend, mppi::BackendChoice::kCuda);
  EXPECT_EQ(c.controller.noise_convention, mppi::NoiseConvention::kWilliams);
  EXPECT_EQ(c.controller.weighting, mppi::Weighting::kCostToGo);
  EXPECT_EQ(c.controller.tail_init, mppi::TailInit::kRepeat);
  EXPECT_EQ(c.controller.cuda_fusion, mppi::CudaFusion::kOff);
  EXPECT_FALSE(c.controller.cuda_graph);
  EXPECT_FALSE(c.controller.cuda_presample);
  EXPECT_TRUE(c.controller.cuda_stage_events);
  EXPECT_EQ(c.controller.reference_path_capacity, 16);
  const mppi::ControllerSettings d;
  EXPECT_TRUE(d.cuda_graph);
  EXPECT_TRUE(d.cuda_presample);
  EXPECT_FALSE(d.cuda_stage_events);
  EXPECT_EQ(d.reference_path_capacity, 1024);
  EXPECT_EQ(d.cuda_fusion, mppi::CudaFusion::kAuto);
  EXPECT_STREQ(mppi::setting_name(mppi::CudaFusion::kOn), "on");
  EXPECT_STREQ(mppi::setting_name(mppi::TailInit::kNominal), "nominal");
  EXPECT_EQ(mppi::setting_name(static_cast<mppi::Weighting>(5)), nullptr);
  const mppi::ConfigError e =
      parse_error("dynamics: {plugin: d}\ncosts: [{plugin: c}]\ncontroller: {tail_init: hold}\n");
  EXPECT_EQ(std::string(e.what()),
            "inline.yaml:3:25: controller.tail_init: 'hold' is not one of {zero, repeat, nominal}");
}

}  // namespace

namespace {

std::string temp_dir() {
  const std::string d = std::string(MPPI_TEST_BINARY_DIR) + "/config_input_" + std::to_string(::getpid());
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace

// A FIFO or a device given as the pipeline file is refused at once (no wait
// for a FIFO's writer, no read of /dev/zero until memory runs out), and so is
// a file over kMaxConfigFileBytes.
TEST(Config, NonRegularAndOversizedFilesAreRefused) {
  mppi::ConfigError e = load_error("/dev/zero");
  EXPECT_EQ(std::string(e.what()), "/dev/zero: is a character device, not a regular file; give a pipeline file on disk");
  const std::string dir = temp_dir();
  const std::string fifo = dir + "/fifo.yaml";
  std::remove(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  e = load_error(fifo);
  EXPECT_EQ(std::string(e.what()), fifo + ": is a FIFO, not a regular file; give a pipeline file on disk");
  std::remove(fifo.c_str());
  const std::string big = dir + "/big.yaml";
  {
    std::ofstream f(big, std::ios::binary);
    f << "# " << std::string(mppi::kMaxConfigFileBytes, 'x') << "\n";
  }
  e = load_error(big);
  EXPECT_NE(std::string(e.what()).find(big + ": the pipeline file has " +
                                       std::to_string(mppi::kMaxConfigFileBytes + 3) +
                                       " bytes, more than the limit of " + std::to_string(mppi::kMaxConfigFileBytes)),
            std::string::npos) << e.what();
  std::remove(big.c_str());
}

// dt and rate have ranges the loops can keep (1e-300 spun at 100 % CPU, a
// huge rate never advanced time), and their combinations are checked.
TEST(Config, TimingSettingsHaveSaneRangesAndCombinations) {
  const std::string base = "dynamics: {plugin: double_integrator}\ncosts: [{name: nav, plugin: quadratic_goal}]\n";
  auto error_of = [&](const std::string& controller) {
    return std::string(parse_error(base + "controller: {" + controller + "}\n").what());
  };
  std::string e = error_of("dt: 1.0e-300");
  EXPECT_NE(e.find("controller.dt: value 1e-300 is out of range [1e-05, 10]"), std::string::npos) << e;
  e = error_of("rate: 1.0e-300");
  EXPECT_NE(e.find("controller.rate: value 1e-300 is out of range [0.01, 10000]"), std::string::npos) << e;
  e = error_of("rate: 1.0e300");
  EXPECT_NE(e.find("controller.rate: value 1e+300 is out of range [0.01, 10000]"), std::string::npos) << e;
  e = error_of("horizon: 100000, dt: 0.1, rate: 10");
  EXPECT_NE(e.find("controller: horizon 100000 x dt 0.1 s = 10000 s of prediction, more than 3600 s"),
            std::string::npos) << e;
  e = error_of("dt: 0.00001, rate: 0.01");
  EXPECT_NE(e.find("controller: the control period 1 / rate = 100 s is 1e+07 prediction steps of dt 1e-05 s"),
            std::string::npos) << e;
  e = error_of("dt: 10, rate: 10000");
  EXPECT_NE(e.find("prediction steps of dt 10 s, outside [0.001, 1000]"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
  // The limits themselves are accepted.
  mppi::PipelineConfig c = mppi::parse_pipeline(base + "controller: {dt: 0.001, rate: 1000, horizon: 1000}\n",
                                                "inline.yaml");
  EXPECT_EQ(c.controller.rate, 1000.0);
}

// A float parameter's default keeps the float's shortest decimal form.
TEST(Config, FloatDefaultsKeepTheirShortestForm) {
  mppi::ParameterDeclarer p;
  float f = 0;
  p.add("gain", &f, 0.2f);
  const mppi::ParamSpec* s = p.find("gain");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(std::get<double>(s->default_value), 0.2);
  EXPECT_EQ(f, 0.2f);
  s->assign(s->default_value);
  EXPECT_EQ(f, 0.2f);
  float g = 0;
  p.add("tiny", &g, 1e-30f);
  EXPECT_EQ(static_cast<float>(std::get<double>(p.find("tiny")->default_value)), 1e-30f);
}
