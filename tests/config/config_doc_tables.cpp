// Prints the Markdown tables of docs/configuration.md for the core's own
// sections (controller, mission, run) from their declarations:
//   build/tests/mppi_config_doc_tables > /tmp/tables.md
#include <cmath>
#include <cstdio>
#include <string>
#include <variant>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "mppi/config.hpp"

namespace {
std::string value_text(const mppi::ParamValue& v) {
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return fmt::format("{:g}", d); }
    std::string operator()(const std::string& s) const { return "\"" + s + "\""; }
    std::string operator()(const std::vector<double>& l) const { return fmt::format("[{:g}]", fmt::join(l, ", ")); }
    std::string operator()(const std::vector<std::int64_t>& l) const { return fmt::format("[{}]", fmt::join(l, ", ")); }
    std::string operator()(const std::vector<std::string>& l) const { return fmt::format("[{}]", fmt::join(l, ", ")); }
    std::string operator()(const mppi::Matrix& m) const { return m.empty() ? "[]" : "[[...]]"; }
  };
  return std::visit(V{}, v);
}
std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);
}

std::string allowed_text(const mppi::ParamSpec& s) {
  std::string out;
  if (!s.choices.empty()) out = fmt::format("{}", fmt::join(s.choices, ", "));
  const bool int32 = s.type == mppi::ParamType::kInt && s.min == -2147483648.0 && s.max == 2147483647.0;
  if (s.has_range() && !int32) {
    if (std::isinf(s.max)) out += fmt::format("{} {}", s.min_exclusive ? ">" : ">=", num(s.min));
    else if (std::isinf(s.min)) out += fmt::format("{} {}", s.max_exclusive ? "<" : "<=", num(s.max));
    else out += fmt::format("{}{}, {}{}", s.min_exclusive ? "(" : "[", num(s.min), num(s.max), s.max_exclusive ? ")" : "]");
  }
  if (s.min_size > 0 || s.max_size >= 0) {
    if (!out.empty()) out += "; ";
    if (s.min_size == s.max_size) out += fmt::format("{} elements", s.min_size);
    else if (s.max_size < 0) out += fmt::format(">= {} elements", s.min_size);
    else out += fmt::format("{}..{} elements", s.min_size, s.max_size);
  }
  return out;
}

std::string cell(std::string s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else out += c;
  }
  return out;
}
}  // namespace

int main() {
  for (const char* section : {"controller", "mission", "run"}) {
    std::printf("### `%s:`\n\n| key | type | default | allowed | unit | meaning |\n|---|---|---|---|---|---|\n", section);
    for (const auto& s : mppi::core_section_specs(section)) {
      const std::string allowed = cell(allowed_text(s));
      std::printf("| `%s` | %s | %s | %s | %s | %s |\n", s.name.c_str(), mppi::to_string(s.type),
                  s.required ? "**required**" : ("`" + value_text(s.default_value) + "`").c_str(),
                  allowed.c_str(), s.unit.c_str(), cell(s.description).c_str());
    }
    std::printf("\n");
  }
  return 0;
}
