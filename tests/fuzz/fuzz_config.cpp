// libFuzzer target: the pipeline loader on arbitrary text (and one override),
// then every instance's params against declarations of every type.
// Every outcome but a ConfigError or success is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/config.hpp"

namespace {

// One parameter of each type, under names the corpus uses.
void apply_all_types(const mppi::InstanceConfig& inst) {
  bool b = false;
  int i = 0;
  std::int64_t big = 0;
  double d = 0;
  std::string s;
  std::vector<double> dl;
  std::vector<int> il;
  std::vector<std::string> sl;
  mppi::Matrix m;
  mppi::ParameterDeclarer p;
  p.add("b", &b, false);
  p.add("i", &i, 1).range(0, 10);
  p.add("big", &big, std::int64_t{0});
  p.add("w", &d, 1.0).positive();
  p.add("s", &s, std::string("x")).choices({"x", "y"});
  p.add("a", &dl, {}).size_range(0, 4);
  p.add("il", &il, {});
  p.add("sl", &sl, {});
  p.add("Q", &m, {});
  try {
    mppi::apply_parameters(inst, p);
  } catch (const mppi::ConfigError& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  // A line "#set a.b=c" at the start doubles as an override, so that the
  // fuzzer explores --set paths too.
  if (text.rfind("#set ", 0) == 0) {
    const std::size_t nl = text.find('\n');
    overrides.push_back(text.substr(5, nl == std::string::npos ? std::string::npos : nl - 5));
  }
  mppi::PipelineConfig cfg;
  try {
    cfg = mppi::parse_pipeline(text, "fuzz.yaml", overrides);
  } catch (const mppi::ConfigError& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();  // one line, always
    return 0;
  }
  apply_all_types(cfg.dynamics);
  apply_all_types(cfg.world);
  for (const auto& c : cfg.costs) apply_all_types(c);
  // A configuration that loaded must load again from its effective YAML.
  try {
    mppi::parse_pipeline(cfg.effective_yaml, "fuzz.yaml");
  } catch (const mppi::ConfigError&) {
    __builtin_trap();
  }
  return 0;
}
