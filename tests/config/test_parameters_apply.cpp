// apply_parameters(): a plugin's YAML namespace checked against its declarations.
#include <gtest/gtest.h>

#include <string>

#include "mppi/config.hpp"

namespace {

// A plugin-like parameter set covering every type.
struct FakePlugin {
  bool flag = false;
  int count = 0;
  std::int64_t big = 0;
  double gain = 0;
  float scale = 0;
  std::string mode;
  std::vector<double> sigma;
  std::vector<int> ids;
  std::vector<std::string> tags;
  mppi::Matrix Q;
  double needed = 0;

  void declare(mppi::ParameterDeclarer& p, bool with_required = false) {
    p.add("flag", &flag, true);
    p.add("count", &count, 3).range(1, 10);
    p.add("big", &big, std::int64_t{5});
    p.add("gain", &gain, 1.5).positive().unit("N");
    p.add("scale", &scale, 0.5f).range(0, 1);
    p.add("mode", &mode, std::string("mirror")).choices({"mirror", "history"});
    p.add("sigma", &sigma, {1, 2}).size(2).at_least(0);
    p.add("ids", &ids, {});
    p.add("tags", &tags, {}).choices({"a", "b"});
    p.add("Q", &Q, {});
    if (with_required) p.add("needed", &needed, 0.0).required().describe("a value with no default");
  }
};

mppi::InstanceConfig instance(const std::string& params_yaml) {
  const std::string text = "dynamics:\n  plugin: fake\n  params:\n" + params_yaml + "costs: [{plugin: c}]\n";
  return mppi::parse_pipeline(text, "p.yaml").dynamics;
}

std::string apply_error(const mppi::InstanceConfig& inst, FakePlugin* f, bool with_required = false) {
  mppi::ParameterDeclarer p;
  f->declare(p, with_required);
  try {
    mppi::apply_parameters(inst, p);
  } catch (const mppi::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ApplyParameters, AssignsGivenValuesAndDefaults) {
  const auto inst = instance(
      "    flag: false\n    count: 7\n    big: 0x10\n    gain: 2\n    scale: 0.25\n    mode: history\n"
      "    ids: [1, -2]\n    tags: [b, a]\n    Q: [[1, 0], [0, 2.5]]\n");
  FakePlugin f;
  mppi::ParameterDeclarer p;
  f.declare(p);
  mppi::apply_parameters(inst, p);
  EXPECT_FALSE(f.flag);
  EXPECT_EQ(f.count, 7);
  EXPECT_EQ(f.big, 16);
  EXPECT_DOUBLE_EQ(f.gain, 2.0);  // double accepts integers
  EXPECT_FLOAT_EQ(f.scale, 0.25f);
  EXPECT_EQ(f.mode, "history");
  EXPECT_EQ(f.sigma, (std::vector<double>{1, 2}));  // default
  EXPECT_EQ(f.ids, (std::vector<int>{1, -2}));
  EXPECT_EQ(f.tags, (std::vector<std::string>{"b", "a"}));
  ASSERT_EQ(f.Q.size(), 2u);
  EXPECT_DOUBLE_EQ(f.Q[1][1], 2.5);
}

TEST(ApplyParameters, NoParamsGivesDefaults) {
  const auto inst = mppi::parse_pipeline("dynamics: {plugin: fake}\ncosts: [{plugin: c}]\n", "p.yaml").dynamics;
  FakePlugin f;
  f.gain = -7;
  mppi::ParameterDeclarer p;
  f.declare(p);
  f.gain = -7;  // add() writes the default; apply must write it again
  mppi::apply_parameters(inst, p);
  EXPECT_DOUBLE_EQ(f.gain, 1.5);
  EXPECT_EQ(f.count, 3);
}

TEST(ApplyParameters, ErrorsPointAtTheValue) {
  FakePlugin f;
  EXPECT_EQ(apply_error(instance("    count: 2.5\n"), &f),
            "p.yaml:4:12: dynamics.params.count: expected int, got double 2.5");
  EXPECT_EQ(apply_error(instance("    count: 11\n"), &f),
            "p.yaml:4:12: dynamics.params.count: value 11 is out of range [1, 10]");
  EXPECT_EQ(apply_error(instance("    gain: fast\n"), &f),
            "p.yaml:4:11: dynamics.params.gain: expected double, got string 'fast'");
  EXPECT_EQ(apply_error(instance("    gain: \"2\"\n"), &f),
            "p.yaml:4:11: dynamics.params.gain: expected double, got string '2'");
  EXPECT_EQ(apply_error(instance("    mode: mirorr\n"), &f),
            "p.yaml:4:11: dynamics.params.mode: 'mirorr' is not one of {mirror, history}");
  EXPECT_EQ(apply_error(instance("    sigma: [1, 2, 3]\n"), &f),
            "p.yaml:4:12: dynamics.params.sigma: expected 2 elements, got 3");
  EXPECT_EQ(apply_error(instance("    sigma: [1, -2]\n"), &f),
            "p.yaml:4:12: dynamics.params.sigma: element 1 -2 is out of range [0, inf) size 2");
  EXPECT_EQ(apply_error(instance("    sigma: 3\n"), &f),
            "p.yaml:4:12: dynamics.params.sigma: expected list of double, got int 3");
  EXPECT_EQ(apply_error(instance("    ids: [1, 2.0]\n"), &f),
            "p.yaml:4:14: dynamics.params.ids[1]: expected int, got double 2.0");
  EXPECT_EQ(apply_error(instance("    Q: [[1, 2], 3]\n"), &f),
            "p.yaml:4:17: dynamics.params.Q[1]: expected a list (matrix row), got int 3");
  EXPECT_EQ(apply_error(instance("    Q: [[1, 2], [3]]\n"), &f),
            "p.yaml:4:8: dynamics.params.Q: row 1 has 1 elements, row 0 has 2");
  EXPECT_EQ(apply_error(instance("    flag: 1\n"), &f),
            "p.yaml:4:11: dynamics.params.flag: expected bool, got int 1");
  EXPECT_EQ(apply_error(instance("    mode:\n"), &f),
            "p.yaml:4:5: dynamics.params.mode: expected string, got null");
  EXPECT_EQ(apply_error(instance("    gaim: 2\n"), &f),
            "p.yaml:4:5: dynamics.params.gaim: unknown key 'gaim' for plugin 'fake'; did you mean 'gain'?");
  EXPECT_EQ(apply_error(instance("    gain: 2\n"), &f, true),
            "p.yaml:3:3: dynamics.params: missing required key 'needed' (double: a value with no default)");
}

TEST(ApplyParameters, ValidatesEverythingBeforeAssigningAnything) {
  FakePlugin f;
  mppi::ParameterDeclarer p;
  f.declare(p);
  f.count = 99;
  f.gain = 99;
  const auto inst = instance("    count: 5\n    gain: 2\n    mode: nope\n");
  EXPECT_THROW(mppi::apply_parameters(inst, p), mppi::ConfigError);
  EXPECT_EQ(f.count, 99);
  EXPECT_DOUBLE_EQ(f.gain, 99);
}

TEST(ApplyParameters, PluginWithoutParameters) {
  mppi::ParameterDeclarer p;
  try {
    mppi::apply_parameters(instance("    x: 1\n"), p);
    FAIL() << "accepted an undeclared parameter";
  } catch (const mppi::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "p.yaml:4:5: dynamics.params.x: unknown key 'x' for plugin 'fake' (it takes no parameters)");
  }
}

TEST(ApplyParameters, CostInstancesUseTheirName) {
  const auto cfg = mppi::parse_pipeline(
      "dynamics: {plugin: d}\ncosts:\n  - name: nav\n    plugin: c\n    params: {w: -1}\n", "p.yaml");
  double w = 0;
  mppi::ParameterDeclarer p;
  p.add("w", &w, 1.0).at_least(0);
  try {
    mppi::apply_parameters(cfg.costs[0], p);
    FAIL();
  } catch (const mppi::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "p.yaml:5:17: costs.nav.params.w: value -1 is out of range [0, inf)");
  }
}

}  // namespace

namespace {

enum class Edge { kMirror, kHistory, kZero };

struct EnumPlugin {
  Edge edge = Edge::kZero;
  void declare(mppi::ParameterDeclarer& p) {
    p.add_enum("edge", &edge, Edge::kMirror,
               {{"mirror", Edge::kMirror}, {"history", Edge::kHistory}, {"zero", Edge::kZero}})
        .describe("how the ends are padded");
  }
};

TEST(ApplyParameters, EnumParametersTakeTheirSpellingsAndNameTheChoices) {
  EnumPlugin f;
  mppi::ParameterDeclarer p;
  f.declare(p);
  EXPECT_EQ(f.edge, Edge::kMirror) << "the default is written at declaration";
  const mppi::ParamSpec* s = p.find("edge");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->type, mppi::ParamType::kString);
  EXPECT_EQ(std::get<std::string>(s->default_value), "mirror");
  EXPECT_EQ(s->constraint_text(), "{mirror, history, zero}");
  mppi::apply_parameters(instance("    edge: history\n"), p);
  EXPECT_EQ(f.edge, Edge::kHistory);
  mppi::apply_parameters(instance("    edge: zero\n"), p);
  EXPECT_EQ(f.edge, Edge::kZero);
  try {
    mppi::apply_parameters(instance("    edge: wrap\n"), p);
    ADD_FAILURE() << "accepted";
  } catch (const mppi::ConfigError& e) {
    EXPECT_EQ(e.cause(), "'wrap' is not one of {mirror, history, zero}");
  }
  EXPECT_STREQ(mppi::enum_name<Edge>({{"mirror", Edge::kMirror}}, Edge::kMirror), "mirror");
  EXPECT_EQ(mppi::enum_name<Edge>({{"mirror", Edge::kMirror}}, Edge::kZero), nullptr);
  mppi::ParameterDeclarer q;
  Edge e = Edge::kZero;
  EXPECT_THROW(q.add_enum("edge", &e, Edge::kZero, {{"mirror", Edge::kMirror}}), std::logic_error)
      << "a default that is not a choice";
}

}  // namespace
