// The mppi_plugins command line tool, run as a child process.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "mppi/abi.hpp"

namespace {

const std::string kExe = MPPI_PLUGINS_EXE;
const std::string kPlugins = MPPI_REG_TEST_PLUGINS;

struct Result {
  int code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

Result run(const std::string& args, const std::string& env = "") {
  static int n = 0;
  // ctest runs every TEST in its own process, several at once: the pid keeps files apart.
  const std::string err_file = ::testing::TempDir() + "mppi_plugins_err_" +
                               std::to_string(::getpid()) + "_" + std::to_string(n++);
  const std::string cmd = env + " '" + kExe + "' " + args + " 2>'" + err_file + "'";
  Result r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t k;
  while ((k = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, k);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (FILE* f = std::fopen(err_file.c_str(), "r")) {
    while ((k = std::fread(buf, 1, sizeof buf, f)) > 0) r.err.append(buf, k);
    std::fclose(f);
  }
  std::remove(err_file.c_str());
  return r;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(MppiPlugins, ListGroupsByKindMarksShadowedAndListsProblems) {
  const Result r = run("list --plugin-path " + kPlugins + "/shadow_high -p " + kPlugins +
                           "/junk -p " + kPlugins + "/good",
                       "MPPI_PLUGIN_PATH=" + kPlugins + "/shadow_low");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* kind : {"dynamics plugins:", "cost plugins:", "sampler plugins:",
                           "smoother plugins:", "map_source plugins:", "transport plugins:"})
    EXPECT_TRUE(has(r.out, kind)) << kind << "\n" << r.out;
  EXPECT_TRUE(has(r.out, "2. MPPI_PLUGIN_PATH: " + kPlugins + "/shadow_low")) << r.out;
  // The cost table has both reg_shadow entries; the lower one is marked.
  const std::size_t costs = r.out.find("cost plugins:");
  const std::size_t samplers = r.out.find("sampler plugins:");
  ASSERT_LT(costs, samplers);
  const std::string cost_table = r.out.substr(costs, samplers - costs);
  EXPECT_TRUE(has(cost_table, "reg_good_cost")) << cost_table;
  EXPECT_TRUE(has(cost_table, "1.2.3")) << cost_table;
  EXPECT_TRUE(has(cost_table, "constant cost for registry tests")) << cost_table;
  EXPECT_TRUE(has(cost_table, "(shadowed by " + kPlugins +
                                  "/shadow_high/libtest_reg_shadow_high.so)"))
      << cost_table;
  EXPECT_TRUE(has(r.out.substr(samplers), "reg_good_sampler")) << r.out;
  EXPECT_TRUE(has(r.out, "problems:")) << r.out;
  EXPECT_TRUE(has(r.out, "junk/libbroken.so: skipped: not an ELF file")) << r.out;
}

TEST(MppiPlugins, DescribePrintsTheManifestAndEveryParameter) {
  const Result r = run("describe reg_good_cost -p " + kPlugins + "/good");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "kind:        cost")) << r.out;
  EXPECT_TRUE(has(r.out, "library:     " + kPlugins + "/good/libtest_reg_good.so")) << r.out;
  EXPECT_TRUE(has(r.out, "version:     1.2.3")) << r.out;
  EXPECT_TRUE(has(r.out, "CUDA:        no")) << r.out;
  EXPECT_TRUE(has(r.out, "ABI:         " + std::to_string(mppi::kAbiVersion) + " (this core: " +
                             std::to_string(mppi::kAbiVersion) + ")")) << r.out;
  EXPECT_TRUE(has(r.out, "compiler:    ")) << r.out;
  // value: double, default 3 (this plugin's constructor), range [0, 100], unit "1".
  bool found = false;
  std::size_t pos = 0;
  while ((pos = r.out.find("\n  value ", pos)) != std::string::npos) {
    const std::string line = r.out.substr(pos + 1, r.out.find('\n', pos + 1) - pos - 1);
    found = has(line, "double") && has(line, " 3 ") && has(line, "[0, 100]") &&
            has(line, "the constant cost") && has(line, " no ");
    if (found) break;
    ++pos;
  }
  EXPECT_TRUE(found) << r.out;
}

TEST(MppiPlugins, DescribeController) {
  const Result r = run("describe controller");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "rollouts")) << r.out;
  EXPECT_TRUE(has(r.out, "2700")) << r.out;
  EXPECT_TRUE(has(r.out, "{paper, williams}")) << r.out;
}

TEST(MppiPlugins, UnknownNameIsAOneLineErrorWithASuggestion) {
  const Result r = run("describe reg_good_cots -p " + kPlugins + "/good");
  EXPECT_NE(r.code, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_TRUE(has(r.err, "unknown plugin 'reg_good_cots'")) << r.err;
  EXPECT_TRUE(has(r.err, "did you mean 'reg_good_cost'?")) << r.err;
}

TEST(MppiPlugins, DescribeAPluginThatCannotLoad) {
  const Result r = run("describe reg_unresolved -p " + kPlugins + "/unresolved");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(has(r.err, "undefined symbol: mppi_test_function_that_does_not_exist")) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
}

TEST(MppiPlugins, BadCommandLine) {
  EXPECT_NE(run("").code, 0);
  EXPECT_NE(run("frobnicate").code, 0);
  EXPECT_NE(run("describe").code, 0);
}

}  // namespace

namespace {

TEST(MppiPlugins, JsonOutput) {
  const Result d = run("describe reg_good_cost --json -p " + kPlugins + "/good");
  ASSERT_EQ(d.code, 0) << d.err;
  const auto j = nlohmann::json::parse(d.out);
  EXPECT_EQ(j["name"], "reg_good_cost");
  EXPECT_EQ(j["kind"], "cost");
  EXPECT_EQ(j["version"], "1.2.3");
  EXPECT_EQ(j["cuda"], false);
  ASSERT_EQ(j["parameters"].size(), 1u);
  EXPECT_EQ(j["parameters"][0]["name"], "value");
  EXPECT_EQ(j["parameters"][0]["type"], "double");
  EXPECT_DOUBLE_EQ(j["parameters"][0]["default"].get<double>(), 3.0);
  EXPECT_EQ(j["parameters"][0]["unit"], "1");

  const Result l = run("list --json -p " + kPlugins + "/good -p " + kPlugins + "/junk");
  ASSERT_EQ(l.code, 0) << l.err;
  const auto k = nlohmann::json::parse(l.out);
  ASSERT_EQ(k["levels"].size(), 4u);
  EXPECT_EQ(k["levels"][0]["name"], "plugin_paths");
  int good = 0;
  for (const auto& p : k["plugins"]) good += p["library"].get<std::string>().find("/good/") != std::string::npos;
  EXPECT_EQ(good, 2);
  EXPECT_EQ(k["problems"].size(), 2u);

  const Result c = run("describe controller --json");
  ASSERT_EQ(c.code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  bool rollouts = false;
  for (const auto& p : cj["parameters"]) rollouts |= p["name"] == "rollouts" && p["default"] == 2700;
  EXPECT_TRUE(rollouts) << c.out;
}

}  // namespace
