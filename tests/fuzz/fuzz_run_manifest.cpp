// libFuzzer target: the run manifest reader (run.yaml, mppi_run --replay) on
// arbitrary text, then the pipeline loader on the configuration it holds, as
// --replay does. Every outcome but false + one line, a ConfigError or success
// is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "manifest.hpp"
#include "mppi/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  mppi::apps::Manifest m;
  std::string error;
  if (!mppi::apps::parse_manifest(text, "run.yaml", &m, &error)) {
    if (error.empty() || error.find('\n') != std::string::npos) __builtin_trap();
    return 0;
  }
  try {
    (void)mppi::parse_pipeline(m.config_yaml, "/nonexistent/replayed.yaml", {});
  } catch (const mppi::ConfigError& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) __builtin_trap();
  }
  return 0;
}
