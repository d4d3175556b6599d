// mppi_plugins - list the plugins the registry finds, describe one of them.
//   mppi_plugins list [--plugin-path P]...
//   mppi_plugins describe NAME [--plugin-path P]...
//   mppi_plugins describe controller
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mppi/config.hpp"
#include "mppi/parameters.hpp"
#include "mppi/registry.hpp"
#include "mppi/settings.hpp"

namespace {

constexpr mppi::PluginKind kKinds[] = {mppi::PluginKind::kDynamics,  mppi::PluginKind::kCost,
                                       mppi::PluginKind::kSampler,   mppi::PluginKind::kSmoother,
                                       mppi::PluginKind::kMapSource, mppi::PluginKind::kTransport,
                                       mppi::PluginKind::kReference, mppi::PluginKind::kParameterization};

std::string number(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  return fmt::format("{}", v);
}

std::string quoted(const std::string& s) { return fmt::format("\"{}\"", s); }

template <class T, class F>
std::string list_text(const std::vector<T>& v, F f) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + f(v[i]);
  return s + "]";
}

/// A default value as it would be written in YAML (flow style).
std::string value_text(const mppi::ParamSpec& s) {
  if (s.required) return "(required)";
  struct V {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return number(d); }
    std::string operator()(const std::string& t) const { return quoted(t); }
    std::string operator()(const std::vector<double>& v) const { return list_text(v, number); }
    std::string operator()(const std::vector<std::int64_t>& v) const {
      return list_text(v, [](std::int64_t i) { return std::to_string(i); });
    }
    std::string operator()(const std::vector<std::string>& v) const { return list_text(v, quoted); }
    std::string operator()(const mppi::Matrix& m) const {
      return list_text(m, [](const std::vector<double>& r) { return list_text(r, number); });
    }
  };
  return std::visit(V{}, s.default_value);
}

std::string pad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s : s + std::string(w - s.size(), ' ');
}

void print_table(const std::vector<std::vector<std::string>>& rows, const std::string& indent) {
  if (rows.empty()) return;
  std::vector<std::size_t> w(rows[0].size(), 0);
  for (const auto& r : rows)
    for (std::size_t c = 0; c + 1 < r.size(); ++c) w[c] = std::max(w[c], r[c].size());
  for (const auto& r : rows) {
    std::string line = indent;
    for (std::size_t c = 0; c < r.size(); ++c) line += c + 1 < r.size() ? pad(r[c], w[c] + 2) : r[c];
    while (!line.empty() && line.back() == ' ') line.pop_back();
    std::printf("%s\n", line.c_str());
  }
}

void print_parameters(const mppi::ParameterDeclarer& d) {
  if (d.specs().empty()) {
    std::printf("parameters:  (none)\n");
    return;
  }
  std::printf("parameters:\n");
  std::vector<std::vector<std::string>> rows{
      {"NAME", "TYPE", "DEFAULT", "CONSTRAINT", "UNIT", "DYNAMIC", "DESCRIPTION"}};
  for (const auto& s : d.specs()) {
    std::string c = s->constraint_text();
    rows.push_back({s->name, mppi::to_string(s->type), value_text(*s), c.empty() ? "-" : c,
                    s->unit.empty() ? "-" : s->unit, s->dynamic ? "yes" : "no", s->description});
  }
  print_table(rows, "  ");
}

nlohmann::json default_json(const mppi::ParamSpec& s) {
  if (s.required) return nullptr;
  return std::visit([](const auto& v) { return nlohmann::json(v); }, s.default_value);
}

nlohmann::json parameters_json(const mppi::ParameterDeclarer& d) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& s : d.specs())
    a.push_back({{"name", s->name}, {"type", mppi::to_string(s->type)}, {"default", default_json(*s)},
                 {"required", s->required}, {"constraint", s->constraint_text()},
                 {"unit", s->unit}, {"dynamic", s->dynamic}, {"description", s->description}});
  return a;
}

nlohmann::json info_json(const mppi::Registry& r, const mppi::PluginInfo& p) {
  return {{"name", p.name}, {"kind", mppi::to_string(p.kind)}, {"version", p.version},
          {"library", p.library}, {"level", r.search_levels()[p.level].name},
          {"compiler", p.compiler}, {"abi_version", p.abi_version},
          {"eigen_max_align", p.eigen_max_align}, {"cuda", p.has_cuda()},
          {"description", p.description}, {"shadowed", p.shadowed},
          {"shadowed_by", p.shadowed_by}, {"duplicate_of", p.duplicate_of}};
}

mppi::RegistryOptions options_from(const std::vector<std::string>& paths) {
  mppi::RegistryOptions o;
  o.plugin_paths = paths;
  return o;
}

void print_levels(const mppi::Registry& r) {
  std::printf("search levels (highest precedence first):\n");
  int i = 1;
  for (const auto& l : r.search_levels()) {
    std::string paths;
    for (const auto& p : l.paths) paths += (paths.empty() ? "" : ":") + p;
    std::printf("  %d. %s: %s\n", i++, l.name.c_str(), paths.empty() ? "(none)" : paths.c_str());
  }
}

int cmd_list(const std::vector<std::string>& paths, bool json) {
  mppi::Registry r(options_from(paths));
  if (json) {
    nlohmann::json j = {{"levels", nlohmann::json::array()}, {"plugins", nlohmann::json::array()},
                        {"problems", r.problems()}};
    for (const auto& l : r.search_levels()) j["levels"].push_back({{"name", l.name}, {"paths", l.paths}});
    for (const auto& p : r.plugins()) j["plugins"].push_back(info_json(r, p));
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  print_levels(r);
  // By name within a kind; entries of one name stay in search order (winner first).
  std::vector<const mppi::PluginInfo*> sorted;
  for (const auto& p : r.plugins()) sorted.push_back(&p);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const mppi::PluginInfo* a, const mppi::PluginInfo* b) { return a->name < b->name; });
  for (mppi::PluginKind k : kKinds) {
    std::vector<std::vector<std::string>> rows{{"NAME", "VERSION", "LIBRARY", "DESCRIPTION"}};
    for (const mppi::PluginInfo* pp : sorted) {
      const mppi::PluginInfo& p = *pp;
      if (p.kind != k) continue;
      std::string desc = p.description;
      if (p.abi_version != mppi::kAbiVersion)
        desc += fmt::format(" (ABI {} != {}: unusable)", p.abi_version, mppi::kAbiVersion);
      if (!p.duplicate_of.empty() && !p.shadowed)
        desc += fmt::format(" (duplicate: also in {})", p.duplicate_of);
      if (p.shadowed)
        desc += p.level == (r.find(p.name) ? r.find(p.name)->level : -1)
                    ? fmt::format(" (duplicate of {})", p.shadowed_by)
                    : fmt::format(" (shadowed by {})", p.shadowed_by);
      rows.push_back({p.name, p.version, p.library, desc});
    }
    std::printf("\n%s plugins:%s\n", mppi::to_string(k), rows.size() == 1 ? " (none)" : "");
    if (rows.size() > 1) print_table(rows, "  ");
  }
  if (!r.problems().empty()) {
    std::printf("\nproblems:\n");
    for (const auto& p : r.problems()) std::printf("  %s\n", p.c_str());
  }
  return 0;
}

int cmd_describe(const std::string& name, const std::vector<std::string>& paths, bool json) {
  if (name == "controller") {
    mppi::ControllerSettings cs;
    mppi::ParameterDeclarer d;
    cs.declare(d);
    if (json) {
      nlohmann::json j = {{"name", "controller"}, {"kind", "controller"}, {"parameters", parameters_json(d)}};
      std::printf("%s\n", j.dump(2).c_str());
      return 0;
    }
    std::printf("name:        controller\n");
    std::printf("kind:        core settings (YAML section `controller:`)\n");
    print_parameters(d);
    return 0;
  }
  mppi::Registry r(options_from(paths));
  const mppi::PluginInfo* info = r.find(name);
  if (!info) {
    std::vector<std::string> names;
    for (const auto& p : r.plugins())
      if (!p.shadowed) names.push_back(p.name);
    names.push_back("controller");
    std::string hint = mppi::nearest_match(name, names);
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    std::fprintf(stderr, "mppi_plugins: unknown plugin '%s' (known: %s)%s\n", name.c_str(),
                 known.c_str(), hint.empty() ? "" : fmt::format("; did you mean '{}'?", hint).c_str());
    return 2;
  }
  if (json) {
    std::string err;
    auto obj = r.create(name, info->kind, &err);
    if (!obj) {
      std::fprintf(stderr, "mppi_plugins: %s\n", err.c_str());
      return 1;
    }
    mppi::ParameterDeclarer d;
    obj->declare_parameters(d);
    nlohmann::json j = info_json(r, *info);
    j["parameters"] = parameters_json(d);
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("name:        %s\n", info->name.c_str());
  std::printf("kind:        %s\n", mppi::to_string(info->kind));
  std::printf("library:     %s\n", info->library.c_str());
  std::printf("level:       %s\n", r.search_levels()[info->level].name.c_str());
  std::printf("version:     %s\n", info->version.c_str());
  std::printf("compiler:    %s\n", info->compiler.c_str());
  std::printf("ABI:         %u (this core: %u)\n", info->abi_version, mppi::kAbiVersion);
  std::printf("Eigen align: %u (this core: %d)\n", info->eigen_max_align, EIGEN_MAX_ALIGN_BYTES);
  std::printf("CUDA:        %s\n", info->has_cuda() ? "yes" : "no");
  std::printf("description: %s\n", info->description.c_str());
  for (const auto& p : r.plugins())
    if (p.name == name && p.shadowed)
      std::printf("shadowed:    %s (%s)\n", p.library.c_str(), r.search_levels()[p.level].name.c_str());
  std::string err;
  auto obj = r.create(name, info->kind, &err);
  if (!obj) {
    std::fprintf(stderr, "mppi_plugins: %s\n", err.c_str());
    return 1;
  }
  mppi::ParameterDeclarer d;
  try {
    obj->declare_parameters(d);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi_plugins: plugin '%s' (library %s): declare_parameters threw: %s\n",
                 name.c_str(), info->library.c_str(), e.what());
    return 1;
  }
  print_parameters(d);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"List and describe the plugins the mppi registry finds"};
  app.require_subcommand(1);
  std::vector<std::string> paths;
  bool json = false;
  auto* list = app.add_subcommand("list", "table of every plugin found, grouped by kind");
  list->add_option("--plugin-path,-p", paths, "extra directory or library, searched first (repeatable)");
  list->add_flag("--json", json, "machine-readable output");
  auto* describe = app.add_subcommand("describe", "one plugin's manifest and parameters");
  std::string name;
  describe->add_option("name", name, "plugin name, or 'controller' for the controller settings")
      ->required();
  describe->add_option("--plugin-path,-p", paths, "extra directory or library, searched first (repeatable)");
  describe->add_flag("--json", json, "machine-readable output");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*list) return cmd_list(paths, json);
    return cmd_describe(name, paths, json);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mppi_plugins: %s\n", e.what());
    return 1;
  }
}
