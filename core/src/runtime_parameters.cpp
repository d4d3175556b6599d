#include "mppi/runtime_parameters.hpp"

#include <exception>

#include <fmt/format.h>

#include "mppi/config.hpp"

namespace mppi {

void RuntimeParameters::add(const std::string& instance, const std::string& plugin, Plugin* owner,
                            std::unique_ptr<ParameterDeclarer> declared) {
  for (const auto& s : declared->specs()) {
    Entry e;
    e.name = instance + "." + s->name;
    e.instance = instance;
    e.plugin = plugin;
    e.spec = s.get();
    e.owner = owner;
    entries_.push_back(std::move(e));
  }
  declared_.push_back(std::move(declared));
}

const RuntimeParameters::Entry* RuntimeParameters::find(const std::string& name) const {
  for (const auto& e : entries_) {
    if (e.name == name || name == e.instance + ".params." + e.spec->name) return &e;
  }
  return nullptr;
}

bool RuntimeParameters::set(const std::string& name, const ParamValue& value, std::string* why) {
  std::string dummy;
  std::string& err = why ? *why : dummy;
  const Entry* e = find(name);
  if (!e) {
    std::vector<std::string> names;
    for (const auto& x : entries_) names.push_back(x.name);
    const std::string near = nearest_match(name, names);
    err = fmt::format("no parameter '{}'{}", name, near.empty() ? "" : fmt::format("; did you mean '{}'?", near));
    return false;
  }
  ParamSpec& s = *e->spec;
  if (!s.dynamic) {
    err = fmt::format("{}: read-only while running (plugin '{}' does not declare it dynamic); set it in the YAML",
                      e->name, e->plugin);
    return false;
  }
  std::string cause;
  if (!s.IsValid(value, &cause)) {
    err = fmt::format("{}: {}", e->name, cause);
    return false;
  }
  const ParamValue old = s.current;
  s.assign(value);
  if (!e->owner->parameter_changed(s.name, &cause)) {
    s.assign(old);
    std::string ignored;
    e->owner->parameter_changed(s.name, &ignored);  // back to the previous state
    err = fmt::format("{}: refused by plugin '{}': {}", e->name, e->plugin, cause);
    return false;
  }
  return true;
}

bool RuntimeParameters::set_yaml(const std::string& name, const std::string& text, std::string* why) {
  const Entry* e = find(name);
  if (!e) return set(name, ParamValue{}, why);  // the unknown-name message
  ParamValue v;
  try {
    v = parse_parameter_value(*e->spec, text, e->name);
  } catch (const std::exception& ex) {
    if (why) *why = ex.what();
    return false;
  }
  return set(name, v, why);
}

}  // namespace mppi
