// summary_json.hpp - a run folder's summary.json, read by tests that start mppi_run or mppi_sim
// as processes.
#pragma once

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

namespace mppi_test {

/// The parsed file; null when it is missing or does not parse.
inline nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream f(p);
  if (!f) return {};
  try {
    return nlohmann::json::parse(f);
  } catch (...) {
    return {};
  }
}

/// Metric `key` of a summary: from its "metrics" object, else the top-level number; -1 if neither.
inline double num(const nlohmann::json& j, const char* key) {
  if (j.contains("metrics") && j["metrics"].contains(key)) return j["metrics"][key].get<double>();
  if (j.contains(key) && j[key].is_number()) return j[key].get<double>();
  return -1;
}

}  // namespace mppi_test
