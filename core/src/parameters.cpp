#include "mppi/parameters.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace mppi {

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kDoubleList: return "list of double";
    case ParamType::kIntList: return "list of int";
    case ParamType::kStringList: return "list of string";
    case ParamType::kMatrix: return "matrix (list of lists of double)";
  }
  return "?";
}

bool ParamSpec::has_range() const { return std::isfinite(min) || std::isfinite(max); }

static std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return fmt::format("{}", v);  // shortest exact form: 16777216, not 1.67772e+07
}

std::string ParamSpec::constraint_text() const {
  std::string out;
  if (!choices.empty()) out = fmt::format("{{{}}}", fmt::join(choices, ", "));
  if (has_range()) {
    // an infinite bound is never attained: (0, inf), (-inf, 1]
    out += fmt::format("{}{}, {}{}", min_exclusive || std::isinf(min) ? "(" : "[", num(min), num(max),
                       max_exclusive || std::isinf(max) ? ")" : "]");
  }
  if (min_size > 0 || max_size >= 0) {
    if (!out.empty()) out += " ";
    if (min_size == max_size) out += fmt::format("size {}", min_size);
    else if (max_size < 0) out += fmt::format("size >= {}", min_size);
    else out += fmt::format("size {}..{}", min_size, max_size);
  }
  return out;
}

namespace {
bool check_number(const ParamSpec& s, double v, std::string* error, const char* what) {
  if (!std::isfinite(v)) {
    if (error) *error = fmt::format("{} must be finite, got {}", what, num(v));
    return false;
  }
  const bool lo_ok = s.min_exclusive ? v > s.min : v >= s.min;
  const bool hi_ok = s.max_exclusive ? v < s.max : v <= s.max;
  if (!lo_ok || !hi_ok) {
    if (error) *error = fmt::format("{} {} is out of range {}", what, num(v), s.constraint_text());
    return false;
  }
  return true;
}
bool check_choice(const ParamSpec& s, const std::string& v, std::string* error) {
  if (s.choices.empty()) return true;
  for (const auto& c : s.choices) if (c == v) return true;
  if (error) *error = fmt::format("'{}' is not one of {{{}}}", v, fmt::join(s.choices, ", "));
  return false;
}
bool check_size(const ParamSpec& s, std::size_t n, std::string* error) {
  const int in = static_cast<int>(n);
  if (in < s.min_size || (s.max_size >= 0 && in > s.max_size)) {
    if (error) {
      if (s.min_size == s.max_size) *error = fmt::format("expected {} elements, got {}", s.min_size, n);
      else *error = fmt::format("expected {} elements, got {}", s.constraint_text(), n);
    }
    return false;
  }
  return true;
}
}  // namespace

bool ParamSpec::IsValid(const ParamValue& v, std::string* error) const {
  auto type_error = [&]() {
    if (error) *error = fmt::format("expected {}", to_string(type));
    return false;
  };
  switch (type) {
    case ParamType::kBool:
      return std::holds_alternative<bool>(v) ? true : type_error();
    case ParamType::kInt:
      if (!std::holds_alternative<std::int64_t>(v)) return type_error();
      return check_number(*this, static_cast<double>(std::get<std::int64_t>(v)), error, "value");
    case ParamType::kDouble:
      if (!std::holds_alternative<double>(v)) return type_error();
      return check_number(*this, std::get<double>(v), error, "value");
    case ParamType::kString:
      if (!std::holds_alternative<std::string>(v)) return type_error();
      return check_choice(*this, std::get<std::string>(v), error);
    case ParamType::kDoubleList: {
      if (!std::holds_alternative<std::vector<double>>(v)) return type_error();
      const auto& l = std::get<std::vector<double>>(v);
      if (!check_size(*this, l.size(), error)) return false;
      for (std::size_t i = 0; i < l.size(); ++i) {
        const std::string what = fmt::format("element {}", i);
        if (!check_number(*this, l[i], error, what.c_str())) return false;
      }
      return true;
    }
    case ParamType::kIntList: {
      if (!std::holds_alternative<std::vector<std::int64_t>>(v)) return type_error();
      const auto& l = std::get<std::vector<std::int64_t>>(v);
      if (!check_size(*this, l.size(), error)) return false;
      for (std::size_t i = 0; i < l.size(); ++i) {
        const std::string what = fmt::format("element {}", i);
        if (!check_number(*this, static_cast<double>(l[i]), error, what.c_str())) return false;
      }
      return true;
    }
    case ParamType::kStringList: {
      if (!std::holds_alternative<std::vector<std::string>>(v)) return type_error();
      const auto& l = std::get<std::vector<std::string>>(v);
      if (!check_size(*this, l.size(), error)) return false;
      for (const auto& e : l) if (!check_choice(*this, e, error)) return false;
      return true;
    }
    case ParamType::kMatrix: {
      if (!std::holds_alternative<Matrix>(v)) return type_error();
      const auto& m = std::get<Matrix>(v);
      if (!check_size(*this, m.size(), error)) return false;
      for (std::size_t r = 0; r < m.size(); ++r) {
        if (m[r].size() != m[0].size()) {
          if (error) *error = fmt::format("row {} has {} elements, row 0 has {}", r, m[r].size(), m[0].size());
          return false;
        }
        for (std::size_t c = 0; c < m[r].size(); ++c) {
          const std::string what = fmt::format("element ({}, {})", r, c);
          if (!check_number(*this, m[r][c], error, what.c_str())) return false;
        }
      }
      return true;
    }
  }
  return type_error();
}

ParamSpec* ParameterDeclarer::push(const std::string& name, ParamType t, ParamValue def,
                                   std::function<void(const ParamValue&)> assign) {
  for (const auto& s : specs_) {
    if (s->name == name) throw std::logic_error("parameter '" + name + "' declared twice");
  }
  auto s = std::make_unique<ParamSpec>();
  s->name = name;
  s->type = t;
  s->default_value = std::move(def);
  s->current = s->default_value;
  ParamSpec* spec = s.get();
  s->assign = [spec, a = std::move(assign)](const ParamValue& v) {
    a(v);
    spec->current = v;
  };
  if (t == ParamType::kInt || t == ParamType::kDouble || t == ParamType::kBool || t == ParamType::kString) {
    s->min_size = 0;
    s->max_size = -1;
  }
  specs_.push_back(std::move(s));
  return specs_.back().get();
}

const ParamSpec* ParameterDeclarer::find(const std::string& name) const {
  for (const auto& s : specs_) if (s->name == name) return s.get();
  return nullptr;
}

ParamBuilder ParameterDeclarer::add(const std::string& name, bool* target, bool def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kBool, def, [target](const ParamValue& v) { *target = std::get<bool>(v); }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, int* target, int def) {
  *target = def;
  auto b = ParamBuilder(push(name, ParamType::kInt, static_cast<std::int64_t>(def), [target](const ParamValue& v) {
    *target = static_cast<int>(std::get<std::int64_t>(v));
  }));
  b.range(-2147483648.0, 2147483647.0);
  return b;
}
ParamBuilder ParameterDeclarer::add(const std::string& name, std::int64_t* target, std::int64_t def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kInt, def, [target](const ParamValue& v) {
    *target = std::get<std::int64_t>(v);
  }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, double* target, double def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kDouble, def, [target](const ParamValue& v) { *target = std::get<double>(v); }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, float* target, float def) {
  *target = def;
  // The default is kept as the double of the float's shortest decimal form
  // (0.2f is kept as 0.2, not 0.20000000298023224): it prints as declared
  // and converts back to the same float.
  const double shortest = std::strtod(fmt::format("{}", def).c_str(), nullptr);
  const double kept = static_cast<float>(shortest) == def ? shortest : static_cast<double>(def);
  return ParamBuilder(push(name, ParamType::kDouble, kept, [target](const ParamValue& v) {
    *target = static_cast<float>(std::get<double>(v));
  }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, std::string* target, std::string def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kString, def, [target](const ParamValue& v) { *target = std::get<std::string>(v); }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, std::vector<double>* target, std::vector<double> def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kDoubleList, def, [target](const ParamValue& v) {
    *target = std::get<std::vector<double>>(v);
  }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, std::vector<int>* target, std::vector<int> def) {
  *target = def;
  std::vector<std::int64_t> d(def.begin(), def.end());
  return ParamBuilder(push(name, ParamType::kIntList, d, [target](const ParamValue& v) {
    const auto& l = std::get<std::vector<std::int64_t>>(v);
    target->assign(l.begin(), l.end());
  }));
}
ParamBuilder ParameterDeclarer::add(const std::string& name, std::vector<std::string>* target,
                                    std::vector<std::string> def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kStringList, def, [target](const ParamValue& v) {
    *target = std::get<std::vector<std::string>>(v);
  }));
}
ParamBuilder ParameterDeclarer::add_choice(const std::string& name, std::vector<std::string> names,
                                          const char* def_name, std::function<void(std::size_t)> assign) {
  if (def_name == nullptr) throw std::logic_error("parameter '" + name + "': the default is not one of its choices");
  auto b = ParamBuilder(push(name, ParamType::kString, std::string(def_name),
                             [names, assign = std::move(assign)](const ParamValue& v) {
                               const std::string& s = std::get<std::string>(v);
                               for (std::size_t i = 0; i < names.size(); ++i)
                                 if (names[i] == s) assign(i);
                             }));
  b.choices(std::move(names));
  return b;
}

ParamBuilder ParameterDeclarer::add(const std::string& name, Matrix* target, Matrix def) {
  *target = def;
  return ParamBuilder(push(name, ParamType::kMatrix, def, [target](const ParamValue& v) { *target = std::get<Matrix>(v); }));
}

}  // namespace mppi
