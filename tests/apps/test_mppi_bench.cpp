// mppi_bench as a program, run as a child process: every --sampler and
// --parameterization preset builds and runs on the CPU backend (the JSON
// names what ran and the overrides the presets made from the config's sigma),
// --set comes after the presets, and a preset the problem cannot serve is a
// one-line error with exit code 2.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string output;
  nlohmann::json json;
};

// mppi_bench on the 3D double integrator at a small size, with `args`.
Result bench(const std::string& args) {
  static int n = 0;
  const fs::path dir = fs::temp_directory_path() / ("mppi_bench_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path json = dir / ("run" + std::to_string(n) + ".json"), out = dir / ("run" + std::to_string(n) + ".txt");
  ++n;
  const std::string cmd = std::string(MPPI_BENCH_EXE) + " " + MPPI_TEST_SOURCE_DIR +
                          "/config/bench_double_integrator.yaml --backend cpu --rollouts 64 --horizon 60 --threads 1 "
                          "--iterations 2 --warmup 0 --json " + json.string() + " " + args + " > " + out.string() +
                          " 2>&1";
  Result r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream o(out);
  std::stringstream ss;
  ss << o.rdbuf();
  r.output = ss.str();
  if (r.code == 0) {
    std::ifstream j(json);
    r.json = nlohmann::json::parse(j, nullptr, false);
  }
  return r;
}

bool has_override(const nlohmann::json& j, const std::string& text) {
  for (const auto& o : j["overrides"])
    if (o.get<std::string>().find(text) != std::string::npos) return true;
  return false;
}

TEST(MppiBench, EverySamplerPresetRuns) {
  // The config's sampler: gaussian, sigma [1, 1, 1].
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"gaussian", "sampler.params={sigma: [1,1,1]}"},
      {"colored", "exponents: [1,1,1]"},
      {"nln", "sigma: [0.3125,0.3125,0.3125]"},
      {"mixture", "shares: [0.05], modes: [nominal], means: [[0,0,0]], sigma_scales: [0.5]"},
  };
  for (const auto& [name, expected] : cases) {
    const Result r = bench("--sampler " + name);
    ASSERT_EQ(r.code, 0) << name << ": " << r.output;
    ASSERT_TRUE(r.json.is_object()) << name;
    EXPECT_EQ(r.json["sampler"], name);
    EXPECT_EQ(r.json["parameterization"], "none");
    EXPECT_TRUE(has_override(r.json, expected)) << name << ": " << r.json["overrides"].dump();
    EXPECT_EQ(r.json["iterations"], 2);
  }
}

TEST(MppiBench, EveryParameterizationPresetRuns) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"none", "none"}, {"direct", "direct"}, {"smooth", "smooth"}, {"spline-linear", "spline"},
      {"spline-cubic", "spline"}};
  for (const auto& [name, plugin] : cases) {
    const Result r = bench("--parameterization " + name + " --knots 5");
    ASSERT_EQ(r.code, 0) << name << ": " << r.output;
    ASSERT_TRUE(r.json.is_object()) << name;
    EXPECT_EQ(r.json["parameterization"], plugin) << name;
    EXPECT_EQ(r.json["sampler"], "gaussian") << name;
    if (name == "spline-cubic") {
      EXPECT_TRUE(has_override(r.json, "knots: 5, interpolation: cubic"));
    }
    if (name == "spline-linear") {
      EXPECT_TRUE(has_override(r.json, "knots: 5, interpolation: linear"));
    }
  }
  // Both at once, --set applied after the presets.
  const Result r = bench("--sampler nln --parameterization smooth --set parameterization.params.smoothness=[2.0]");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.json["sampler"], "nln");
  EXPECT_EQ(r.json["parameterization"], "smooth");
  const auto& o = r.json["overrides"];
  ASSERT_GE(o.size(), 2u);
  std::size_t preset = o.size(), set = o.size();
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (o[i].get<std::string>().find("smoothness: [1.0]") != std::string::npos) preset = i;
    if (o[i].get<std::string>().find("smoothness=[2.0]") != std::string::npos) set = i;
  }
  EXPECT_LT(preset, set) << o.dump();
  EXPECT_LT(set, o.size()) << o.dump();
}

TEST(MppiBench, PresetTheProblemCannotServeIsAOneLineError) {
  const Result r = bench("--parameterization spline-cubic --knots 61");  // horizon 60
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("knots 61 is outside 2..horizon (60 steps)"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;  // one line
  const Result bad = bench("--sampler pink");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("pink"), std::string::npos) << bad.output;
}

}  // namespace
