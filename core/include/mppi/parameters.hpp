// mppi/parameters.hpp - typed parameter declarations for plugins.
//
// A plugin declares each parameter once, in on_declare_parameters(), binding it
// to one of its own members, with a default, a range or a list of choices, a
// unit, a description and whether it may change at run time:
//
//   void on_declare_parameters(mppi::ParameterDeclarer& p) override {
//     p.add("mass", &mass_, 0.716).range(0.01, 100.0).unit("kg")
//         .describe("vehicle mass used by the prediction model");
//     p.add("mode", &mode_, std::string("mirror")).choices({"mirror", "history"});
//     p.add_enum("edge", &edge_, Edge::kMirror, {{"mirror", Edge::kMirror}, {"history", Edge::kHistory}});
//   }
//
// The core reads the plugin's YAML namespace, checks every value against its
// declaration (type, range, choices, size, unknown keys with a suggestion) and
// only then writes the members and calls on_init(). There is no string-typed
// parameter map: after validation a plugin reads its own members.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

namespace mppi {

enum class ParamType { kBool, kInt, kDouble, kString, kDoubleList, kIntList, kStringList, kMatrix };
const char* to_string(ParamType t);

using Matrix = std::vector<std::vector<double>>;  ///< row-major rows
using ParamValue = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                                std::vector<std::int64_t>, std::vector<std::string>, Matrix>;

/// Everything known about one declared parameter (used by validation,
/// `mppi_plugins describe` and the documentation generator).
struct ParamSpec {
  std::string name;
  ParamType type = ParamType::kDouble;
  ParamValue default_value;
  bool required = false;                ///< no default: the YAML must give it
  double min = -std::numeric_limits<double>::infinity();  ///< numeric range (per element for lists)
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;
  std::vector<std::string> choices;     ///< allowed strings (string and string-list types)
  int min_size = 0;                     ///< list sizes (-1: unbounded)
  int max_size = -1;
  std::string unit;                     ///< SI unit, e.g. "m/s", "" if dimensionless
  std::string description;
  bool dynamic = false;                 ///< may change while running (RuntimeParameters::set())
  /// The value last written through `assign` (the default until then).
  ParamValue current;
  /// Writes a validated value into the plugin's member. Set by add().
  std::function<void(const ParamValue&)> assign;

  bool has_range() const;
  /// Human-readable range or choices, e.g. "[0.01, 100]" or "{mirror, history}".
  std::string constraint_text() const;
  /// Checks a value against type, range, choices and size; on failure writes
  /// one line (without location) to *error.
  bool IsValid(const ParamValue& v, std::string* error) const;
};

/// One choice of an enum-valued parameter (ParameterDeclarer::add_enum()):
/// its YAML spelling and the value it stands for.
template <class E>
struct EnumChoice {
  const char* name;
  E value;
};

/// The spelling of `v` among `choices`, or null when none has that value.
template <class E>
const char* enum_name(const std::vector<EnumChoice<E>>& choices, E v) {
  for (const auto& c : choices)
    if (c.value == v) return c.name;
  return nullptr;
}

/// Fluent handle returned by ParameterDeclarer::add().
class ParamBuilder {
 public:
  explicit ParamBuilder(ParamSpec* s) : s_(s) {}
  ParamBuilder& range(double lo, double hi) { s_->min = lo; s_->max = hi; return *this; }
  /// lo < value (exclusive lower bound), e.g. positive(): (0, inf)
  ParamBuilder& greater_than(double lo) { s_->min = lo; s_->min_exclusive = true; return *this; }
  ParamBuilder& at_least(double lo) { s_->min = lo; return *this; }
  ParamBuilder& at_most(double hi) { s_->max = hi; return *this; }
  ParamBuilder& positive() { return greater_than(0.0); }
  ParamBuilder& choices(std::vector<std::string> c) { s_->choices = std::move(c); return *this; }
  ParamBuilder& size(int n) { s_->min_size = n; s_->max_size = n; return *this; }
  ParamBuilder& size_range(int lo, int hi) { s_->min_size = lo; s_->max_size = hi; return *this; }
  ParamBuilder& unit(std::string u) { s_->unit = std::move(u); return *this; }
  ParamBuilder& describe(std::string d) { s_->description = std::move(d); return *this; }
  ParamBuilder& dynamic(bool d = true) { s_->dynamic = d; return *this; }
  ParamBuilder& required() { s_->required = true; return *this; }

 private:
  ParamSpec* s_;
};

/// Collects a plugin's declarations. Owned by the core.
class ParameterDeclarer {
 public:
  ParamBuilder add(const std::string& name, bool* target, bool def);
  ParamBuilder add(const std::string& name, int* target, int def);
  ParamBuilder add(const std::string& name, std::int64_t* target, std::int64_t def);
  ParamBuilder add(const std::string& name, double* target, double def);
  ParamBuilder add(const std::string& name, float* target, float def);
  ParamBuilder add(const std::string& name, std::string* target, std::string def);
  ParamBuilder add(const std::string& name, std::vector<double>* target, std::vector<double> def);
  ParamBuilder add(const std::string& name, std::vector<int>* target, std::vector<int> def);
  ParamBuilder add(const std::string& name, std::vector<std::string>* target,
                   std::vector<std::string> def);
  ParamBuilder add(const std::string& name, Matrix* target, Matrix def);
  /// An enum-valued parameter: a string in YAML that must be one of the
  /// choices' spellings (validated and documented like choices(): "'x' is
  /// not one of {a, b}"), written to *target as the value it stands for.
  /// `def` must be one of the choices' values.
  template <class E>
  ParamBuilder add_enum(const std::string& name, E* target, E def, const std::vector<EnumChoice<E>>& choices) {
    std::vector<std::string> names;
    for (const auto& c : choices) names.emplace_back(c.name);
    const char* def_name = enum_name(choices, def);
    *target = def;
    return add_choice(name, std::move(names), def_name, [target, choices](std::size_t i) {
      *target = choices[i].value;
    });
  }

  const std::vector<std::unique_ptr<ParamSpec>>& specs() const { return specs_; }
  const ParamSpec* find(const std::string& name) const;

 private:
  ParamSpec* push(const std::string& name, ParamType t, ParamValue def,
                  std::function<void(const ParamValue&)> assign);
  /// A string parameter restricted to `names`; assign(i) gets the index of the
  /// validated spelling. Throws std::logic_error when def_name is null.
  ParamBuilder add_choice(const std::string& name, std::vector<std::string> names, const char* def_name,
                          std::function<void(std::size_t)> assign);
  std::vector<std::unique_ptr<ParamSpec>> specs_;
};

}  // namespace mppi
