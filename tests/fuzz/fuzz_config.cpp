// libFuzzer target: the pipeline loader on arbitrary text (and one override).
// Every outcome but a ConfigError or success is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mppi/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> overrides;
  // A line "#set a.b=c" at the start doubles as an override, so that the
  // fuzzer explores --set paths too.
  if (text.rfind("#set ", 0) == 0) {
    const std::size_t nl = text.find('\n');
    overrides.push_back(text.substr(5, nl == std::string::npos ? std::string::npos : nl - 5));
  }
  std::string effective;
  try {
    effective = mppi::parse_pipeline(text, "fuzz.yaml", overrides).effective_yaml;
  } catch (const mppi::ConfigError& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();  // one line, always
    return 0;
  }
  // A configuration that loaded must load again from its effective YAML.
  try {
    mppi::parse_pipeline(effective, "fuzz.yaml");
  } catch (const mppi::ConfigError&) {
    __builtin_trap();
  }
  return 0;
}
