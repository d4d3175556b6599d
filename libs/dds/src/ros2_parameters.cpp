// ros2_parameters.cpp - see mppi/dds/ros2_parameters.hpp.
#include "mppi/dds/ros2_parameters.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <set>

#include <fmt/format.h>

#include "mppi/config.hpp"
#include "mppi/dds/wire.hpp"
#include "mppi/log_text.hpp"

namespace mppi {
namespace dds {

std::uint8_t ros2_type(ParamType t) {
  switch (t) {
    case ParamType::kBool: return kRosBool;
    case ParamType::kInt: return kRosInteger;
    case ParamType::kDouble: return kRosDouble;
    case ParamType::kString: return kRosString;
    case ParamType::kDoubleList: return kRosDoubleArray;
    case ParamType::kIntList: return kRosIntegerArray;
    case ParamType::kStringList: return kRosStringArray;
    case ParamType::kMatrix: return kRosString;  // its YAML text
  }
  return kRosNotSet;
}

const char* ros2_type_name(std::uint8_t t) {
  switch (t) {
    case kRosNotSet: return "not set";
    case kRosBool: return "bool";
    case kRosInteger: return "integer";
    case kRosDouble: return "double";
    case kRosString: return "string";
    case kRosByteArray: return "byte array";
    case kRosBoolArray: return "bool array";
    case kRosIntegerArray: return "integer array";
    case kRosDoubleArray: return "double array";
    case kRosStringArray: return "string array";
  }
  return "unknown type";
}

namespace {

std::string yaml_double(double v) { return fmt::format("{:.17g}", v); }

std::string yaml_string(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

std::string matrix_yaml(const Matrix& m) {
  std::string out = "[";
  for (std::size_t r = 0; r < m.size(); ++r) {
    out += r ? ", [" : "[";
    for (std::size_t c = 0; c < m[r].size(); ++c) out += (c ? ", " : "") + yaml_double(m[r][c]);
    out += "]";
  }
  return out + "]";
}

template <class T, class F>
std::string yaml_list(const std::vector<T>& v, F&& item) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + item(v[i]);
  return out + "]";
}

double wall_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

rcl::ParameterValue_ to_ros2(const ParamSpec& spec, const ParamValue& v) {
  rcl::ParameterValue_ out;
  out.type(ros2_type(spec.type));
  if (const auto* b = std::get_if<bool>(&v)) out.bool_value(*b);
  else if (const auto* i = std::get_if<std::int64_t>(&v)) out.integer_value(*i);
  else if (const auto* d = std::get_if<double>(&v)) out.double_value(*d);
  else if (const auto* s = std::get_if<std::string>(&v)) out.string_value(*s);
  else if (const auto* dl = std::get_if<std::vector<double>>(&v)) out.double_array_value(*dl);
  else if (const auto* il = std::get_if<std::vector<std::int64_t>>(&v)) out.integer_array_value(*il);
  else if (const auto* sl = std::get_if<std::vector<std::string>>(&v)) out.string_array_value(*sl);
  else if (const auto* m = std::get_if<Matrix>(&v)) out.string_value(matrix_yaml(*m));
  return out;
}

bool ros2_to_yaml(const ParamSpec& spec, const std::string& name, const rcl::ParameterValue_& v, std::string* yaml,
                  std::string* why) {
  const std::uint8_t want = ros2_type(spec.type);
  const std::uint8_t got = v.type();
  const bool int_for_double = spec.type == ParamType::kDouble && got == kRosInteger;
  const bool ints_for_doubles = spec.type == ParamType::kDoubleList && got == kRosIntegerArray;
  if (got != want && !int_for_double && !ints_for_doubles) {
    *why = fmt::format("{}: wrong type, the parameter is of type {} ({}), the value is of type {}", name,
                       ros2_type_name(want), to_string(spec.type), ros2_type_name(got));
    return false;
  }
  auto finite = [&](double d) {
    if (finite_bits(d)) return true;
    *why = fmt::format("{}: {} is not a finite number", name, d);
    return false;
  };
  switch (got) {
    case kRosBool: *yaml = v.bool_value() ? "true" : "false"; return true;
    case kRosInteger: *yaml = std::to_string(v.integer_value()); return true;
    case kRosDouble:
      if (!finite(v.double_value())) return false;
      *yaml = yaml_double(v.double_value());
      return true;
    case kRosString:
      *yaml = spec.type == ParamType::kMatrix ? v.string_value() : yaml_string(v.string_value());
      return true;
    case kRosIntegerArray:
      *yaml = yaml_list(v.integer_array_value(), [](std::int64_t i) { return std::to_string(i); });
      return true;
    case kRosDoubleArray:
      for (double d : v.double_array_value())
        if (!finite(d)) return false;
      *yaml = yaml_list(v.double_array_value(), yaml_double);
      return true;
    case kRosStringArray: *yaml = yaml_list(v.string_array_value(), yaml_string); return true;
  }
  *why = fmt::format("{}: values of type {} are not supported", name, ros2_type_name(got));
  return false;
}

rcl::ParameterDescriptor_ describe(const ParamSpec& spec, const std::string& name) {
  rcl::ParameterDescriptor_ d;
  d.name(name);
  d.type(ros2_type(spec.type));
  std::string text = spec.description;
  if (!spec.unit.empty()) text += (text.empty() ? "[" : " [") + spec.unit + "]";
  d.description(text);
  std::string constraints = spec.constraint_text();
  if (spec.type == ParamType::kMatrix) constraints = "a matrix as YAML text, rows of numbers" +
                                                     (constraints.empty() ? "" : "; " + constraints);
  d.additional_constraints(constraints);
  d.read_only(!spec.dynamic);
  d.dynamic_typing(false);
  const bool finite_range = std::isfinite(spec.min) && std::isfinite(spec.max);
  if (finite_range && (spec.type == ParamType::kDouble || spec.type == ParamType::kDoubleList)) {
    rcl::FloatingPointRange_ r;
    r.from_value(spec.min);
    r.to_value(spec.max);
    r.step(0.0);
    d.floating_point_range().push_back(r);
  } else if (finite_range && (spec.type == ParamType::kInt || spec.type == ParamType::kIntList)) {
    rcl::IntegerRange_ r;
    r.from_value(static_cast<std::int64_t>(std::ceil(spec.min)));
    r.to_value(static_cast<std::int64_t>(std::floor(spec.max)));
    r.step(1);
    d.integer_range().push_back(r);
  }
  return d;
}

rcl::ListParametersResult_ list_names(const std::vector<std::string>& names, const std::vector<std::string>& prefixes,
                                      std::uint64_t depth) {
  auto dots = [](const std::string& s, std::size_t from) {
    std::uint64_t n = 0;
    for (std::size_t i = from; i < s.size(); ++i) n += s[i] == '.';
    return n;
  };
  rcl::ListParametersResult_ out;
  std::set<std::string> seen_prefixes;
  for (const auto& n : names) {
    bool take = prefixes.empty() && (depth == 0 || dots(n, 0) < depth);
    for (const auto& p : prefixes) {
      if (take) break;
      if (n == p) take = true;
      else if (n.size() > p.size() && n.compare(0, p.size(), p) == 0 && n[p.size()] == '.')
        take = depth == 0 || dots(n, p.size() + 1) < depth;
    }
    if (!take) continue;
    out.names().push_back(n);
    const std::size_t last = n.rfind('.');
    if (last != std::string::npos && seen_prefixes.insert(n.substr(0, last)).second)
      out.prefixes().push_back(n.substr(0, last));
  }
  return out;
}

// ---- ParameterServices --------------------------------------------------------
ParameterServices::ParameterServices(ExecutiveControls* controls, std::string node_full_name)
    : controls_(controls), node_(std::move(node_full_name)) {}

ParameterServices::Found ParameterServices::find(const std::string& name) const {
  Found f;
  static const std::string kController = "controller.";
  if (name.compare(0, kController.size(), kController) == 0) {
    const std::string key = name.substr(kController.size());
    for (const auto& s : controls_->controller_settings())
      if (s->name == key) {
        f.spec = s.get();
        f.name = name;
        f.controller = true;
        return f;
      }
    return f;
  }
  if (const auto* e = controls_->parameters().find(name)) {
    f.spec = e->spec;
    f.name = e->name;
  }
  return f;
}

std::vector<std::string> ParameterServices::all_names() const {
  std::vector<std::string> names;
  for (const auto& s : controls_->controller_settings()) names.push_back("controller." + s->name);
  for (const auto& e : controls_->parameters().entries()) names.push_back(e.name);
  return names;
}

void ParameterServices::list(const rcl_srv::ListParameters_Request_& rq, rcl_srv::ListParameters_Response_* out) {
  out->result(list_names(all_names(), rq.prefixes(), rq.depth()));
}

void ParameterServices::describe_parameters(const rcl_srv::DescribeParameters_Request_& rq,
                                            rcl_srv::DescribeParameters_Response_* out) {
  for (const auto& n : rq.names()) {
    const Found f = find(n);
    if (f.spec) {
      out->descriptors().push_back(describe(*f.spec, n));
    } else {
      rcl::ParameterDescriptor_ d;
      d.name(n);
      d.type(kRosNotSet);
      out->descriptors().push_back(d);
    }
  }
}

void ParameterServices::get(const rcl_srv::GetParameters_Request_& rq, rcl_srv::GetParameters_Response_* out) {
  std::string why;
  auto read = [&](std::string*) {
    out->values().clear();
    for (const auto& n : rq.names()) {
      const Found f = find(n);
      if (f.spec) out->values().push_back(to_ros2(*f.spec, f.spec->current));
      else out->values().push_back(rcl::ParameterValue_());  // PARAMETER_NOT_SET
    }
    return true;
  };
  if (!controls_->run_between_cycles(read, &why, timeout_)) out->values().clear();
}

void ParameterServices::get_types(const rcl_srv::GetParameterTypes_Request_& rq,
                                  rcl_srv::GetParameterTypes_Response_* out) {
  for (const auto& n : rq.names()) {
    const Found f = find(n);
    out->types().push_back(f.spec ? ros2_type(f.spec->type) : static_cast<std::uint8_t>(kRosNotSet));
  }
}

bool ParameterServices::check(const rcl::Parameter_& p, std::string* yaml, std::string* why) {
  const Found f = find(p.name());
  if (!f.spec) {
    // The executive's message names the nearest parameter.
    if (p.name().compare(0, 11, "controller.") == 0) *why = fmt::format("no parameter '{}'", log_text(p.name()));
    else controls_->parameters().set(p.name(), ParamValue{}, why);
    return false;
  }
  if (!f.spec->dynamic) {
    *why = f.controller ? fmt::format("{}: read-only while running (a controller setting); set it in the YAML", f.name)
                        : fmt::format("{}: read-only while running (not declared dynamic); set it in the YAML", f.name);
    return false;
  }
  if (!ros2_to_yaml(*f.spec, f.name, p.value(), yaml, why)) return false;
  try {
    const ParamValue v = parse_parameter_value(*f.spec, *yaml, f.name);
    std::string cause;
    if (!f.spec->IsValid(v, &cause)) {
      *why = fmt::format("{}: {}", f.name, cause);
      return false;
    }
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
  return true;
}

void ParameterServices::set(const rcl_srv::SetParameters_Request_& rq, rcl_srv::SetParameters_Response_* out) {
  std::vector<rcl::Parameter_> changed;
  std::string why;
  auto apply = [&](std::string*) {
    out->results().clear();
    changed.clear();
    for (const auto& p : rq.parameters()) {
      rcl::SetParametersResult_ r;
      std::string yaml, reason;
      bool ok = check(p, &yaml, &reason) && controls_->parameters().set_yaml(p.name(), yaml, &reason);
      r.successful(ok);
      r.reason(ok ? std::string() : reason);
      out->results().push_back(r);
      if (ok) {
        const Found f = find(p.name());
        rcl::Parameter_ now;
        now.name(p.name());
        now.value(to_ros2(*f.spec, f.spec->current));
        changed.push_back(now);
      }
    }
    return true;
  };
  if (!controls_->run_between_cycles(apply, &why, timeout_)) {
    out->results().clear();
    changed.clear();
    for (std::size_t i = 0; i < rq.parameters().size(); ++i) {
      rcl::SetParametersResult_ r;
      r.successful(false);
      r.reason(why);
      out->results().push_back(r);
    }
  }
  for (const auto& r : out->results()) (r.successful() ? accepted_ : refused_).fetch_add(1);
  if (!changed.empty()) publish_event(changed);
}

void ParameterServices::set_atomically(const rcl_srv::SetParametersAtomically_Request_& rq,
                                       rcl_srv::SetParametersAtomically_Response_* out) {
  std::vector<rcl::Parameter_> changed;
  std::string why;
  auto apply = [&](std::string* w) {
    changed.clear();
    std::vector<std::string> yaml(rq.parameters().size());
    for (std::size_t i = 0; i < rq.parameters().size(); ++i)
      if (!check(rq.parameters()[i], &yaml[i], w)) return false;
    // All valid: apply in order; a plugin that refuses undoes the ones before.
    std::vector<std::pair<std::string, ParamValue>> before;
    for (std::size_t i = 0; i < rq.parameters().size(); ++i) {
      const auto& p = rq.parameters()[i];
      const Found f = find(p.name());
      const ParamValue old = f.spec->current;
      if (!controls_->parameters().set_yaml(p.name(), yaml[i], w)) {
        std::string ignored;
        for (auto it = before.rbegin(); it != before.rend(); ++it)
          controls_->parameters().set(it->first, it->second, &ignored);
        return false;
      }
      before.emplace_back(p.name(), old);
    }
    for (const auto& p : rq.parameters()) {
      const Found f = find(p.name());
      rcl::Parameter_ now;
      now.name(p.name());
      now.value(to_ros2(*f.spec, f.spec->current));
      changed.push_back(now);
    }
    return true;
  };
  const bool ok = controls_->run_between_cycles(apply, &why, timeout_);
  out->result().successful(ok);
  out->result().reason(ok ? std::string() : why);
  (ok ? accepted_ : refused_).fetch_add(1);
  if (ok && !changed.empty()) publish_event(changed);
}

void ParameterServices::publish_event(const std::vector<rcl::Parameter_>& changed) {
  if (!events_) return;
  rcl::ParameterEvent_ ev;
  to_wire(Stamp::from_seconds(wall_now()), &ev.stamp());
  ev.node(node_);
  ev.changed_parameters(changed);
  events_->write(&ev);
}

bool ParameterServices::attach(ServiceHost* host, std::string* error) {
  ServiceOptions o;
  o.qos = parameters_qos();
  using namespace rcl_srv;
  if (!host->add_server<ListParameters_Request_PubSubType, ListParameters_Response_PubSubType>(
          "~/list_parameters", [this](const RequestId&, const auto& rq, auto* out) { list(rq, out); return true; },
          o, error) ||
      !host->add_server<DescribeParameters_Request_PubSubType, DescribeParameters_Response_PubSubType>(
          "~/describe_parameters",
          [this](const RequestId&, const auto& rq, auto* out) { describe_parameters(rq, out); return true; }, o,
          error) ||
      !host->add_server<GetParameters_Request_PubSubType, GetParameters_Response_PubSubType>(
          "~/get_parameters", [this](const RequestId&, const auto& rq, auto* out) { get(rq, out); return true; }, o,
          error) ||
      !host->add_server<GetParameterTypes_Request_PubSubType, GetParameterTypes_Response_PubSubType>(
          "~/get_parameter_types",
          [this](const RequestId&, const auto& rq, auto* out) { get_types(rq, out); return true; }, o, error) ||
      !host->add_server<SetParameters_Request_PubSubType, SetParameters_Response_PubSubType>(
          "~/set_parameters", [this](const RequestId&, const auto& rq, auto* out) { set(rq, out); return true; }, o,
          error) ||
      !host->add_server<SetParametersAtomically_Request_PubSubType, SetParametersAtomically_Response_PubSubType>(
          "~/set_parameters_atomically",
          [this](const RequestId&, const auto& rq, auto* out) { set_atomically(rq, out); return true; }, o, error))
    return false;
  events_ = host->node().make_writer<rcl::ParameterEvent_PubSubType>("/parameter_events", parameters_qos(), error);
  return events_ != nullptr;
}

}  // namespace dds
}  // namespace mppi
