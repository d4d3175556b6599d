// config.cpp - the YAML pipeline loader: schema, --set overrides, parameter validation.
#include "mppi/config.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include <fmt/format.h>

#include "mppi/file_read.hpp"
#include "yaml_tree.hpp"

namespace mppi {

namespace fs = std::filesystem;
using yaml::Entry;
using yaml::Node;
using yaml::NodePtr;

// ---- marks, errors, suggestions ---------------------------------------------

std::string SourceMark::str() const {
  if (line <= 0) return file;
  return fmt::format("{}:{}:{}", file, line, column);
}

namespace {
std::string make_what(const SourceMark& mark, const std::string& key_path, const std::string& cause) {
  std::string s = mark.str();
  if (!key_path.empty()) s += (s.empty() ? "" : ": ") + key_path;
  s += (s.empty() ? "" : ": ") + cause;
  // always one line
  for (auto& c : s) if (c == '\n' || c == '\r') c = ' ';
  return s;
}
}  // namespace

ConfigError::ConfigError(const SourceMark& mark, const std::string& key_path, const std::string& cause)
    : std::runtime_error(make_what(mark, key_path, cause)), mark_(mark), key_path_(key_path), cause_(cause) {}

namespace {

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string m = nearest_match(word, candidates);
  return m.empty() ? "" : fmt::format("; did you mean '{}'?", m);
}

std::string join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }
std::string index_path(const std::string& a, std::size_t i) { return fmt::format("{}[{}]", a, i); }

[[noreturn]] void fail(const SourceMark& m, const std::string& path, const std::string& cause) {
  throw ConfigError(m, path, cause);
}

std::string type_error(const char* expected, const Node& n) {
  return fmt::format("expected {}, got {}", expected, yaml::describe(n));
}

// ---- YAML value -> ParamValue --------------------------------------------------

bool as_double(const Node& n, double* out) {
  const yaml::Scalar s = yaml::resolve(n);
  if (!n.is_scalar() || !n.plain) return false;
  if (s.type == yaml::ScalarType::kInt) { *out = static_cast<double>(s.i); return true; }
  if (s.type == yaml::ScalarType::kDouble) { *out = s.d; return true; }
  return false;
}
bool as_int(const Node& n, std::int64_t* out) {
  if (!n.is_scalar() || !n.plain) return false;
  const yaml::Scalar s = yaml::resolve(n);
  if (s.type != yaml::ScalarType::kInt) return false;
  *out = s.i;
  return true;
}
bool as_string(const Node& n, std::string* out) {
  if (!n.is_scalar()) return false;
  if (n.plain && yaml::resolve(n).type == yaml::ScalarType::kNull) return false;
  *out = n.value;
  return true;
}

double element_double(const Node& n, const std::string& path) {
  double d = 0;
  if (!as_double(n, &d)) fail(n.mark, path, type_error("double", n));
  return d;
}

ParamValue convert(const Node& n, const ParamSpec& spec, const std::string& path) {
  switch (spec.type) {
    case ParamType::kBool: {
      const yaml::Scalar s = yaml::resolve(n);
      if (!n.is_scalar() || !n.plain || s.type != yaml::ScalarType::kBool) fail(n.mark, path, type_error("bool", n));
      return s.b;
    }
    case ParamType::kInt: {
      std::int64_t i = 0;
      if (!as_int(n, &i)) fail(n.mark, path, type_error("int", n));
      return i;
    }
    case ParamType::kDouble:
      return element_double(n, path);
    case ParamType::kString: {
      std::string s;
      if (!as_string(n, &s)) fail(n.mark, path, type_error("string", n));
      return s;
    }
    case ParamType::kDoubleList: {
      if (!n.is_seq()) fail(n.mark, path, type_error("list of double", n));
      std::vector<double> v;
      v.reserve(n.items.size());
      for (std::size_t i = 0; i < n.items.size(); ++i) v.push_back(element_double(*n.items[i], index_path(path, i)));
      return v;
    }
    case ParamType::kIntList: {
      if (!n.is_seq()) fail(n.mark, path, type_error("list of int", n));
      std::vector<std::int64_t> v;
      v.reserve(n.items.size());
      for (std::size_t i = 0; i < n.items.size(); ++i) {
        std::int64_t x = 0;
        if (!as_int(*n.items[i], &x)) fail(n.items[i]->mark, index_path(path, i), type_error("int", *n.items[i]));
        v.push_back(x);
      }
      return v;
    }
    case ParamType::kStringList: {
      if (!n.is_seq()) fail(n.mark, path, type_error("list of string", n));
      std::vector<std::string> v;
      v.reserve(n.items.size());
      for (std::size_t i = 0; i < n.items.size(); ++i) {
        std::string x;
        if (!as_string(*n.items[i], &x)) fail(n.items[i]->mark, index_path(path, i), type_error("string", *n.items[i]));
        v.push_back(x);
      }
      return v;
    }
    case ParamType::kMatrix: {
      if (!n.is_seq()) fail(n.mark, path, type_error("matrix (list of lists of double)", n));
      Matrix m;
      m.reserve(n.items.size());
      for (std::size_t r = 0; r < n.items.size(); ++r) {
        const Node& row = *n.items[r];
        const std::string rp = index_path(path, r);
        if (!row.is_seq()) fail(row.mark, rp, type_error("a list (matrix row)", row));
        std::vector<double> rv;
        rv.reserve(row.items.size());
        for (std::size_t c = 0; c < row.items.size(); ++c) rv.push_back(element_double(*row.items[c], index_path(rp, c)));
        m.push_back(std::move(rv));
      }
      return m;
    }
  }
  fail(n.mark, path, "unsupported parameter type");
}

/// Validates every key of `map` against `decl` (unknown keys, types, ranges,
/// required ones) and only then assigns all declared parameters, defaults for
/// the ones not given. `skip` lists keys handled by the caller.
void apply_declared(const NodePtr& map, const SourceMark& parent_mark, const std::string& path,
                    const ParameterDeclarer& decl, const std::string& owner,
                    const std::vector<std::string>& skip = {}, const std::string& no_match_hint = "") {
  std::vector<std::pair<const ParamSpec*, ParamValue>> given;
  if (map && !map->is_null()) {
    if (!map->is_map()) fail(map->mark, path, type_error("a mapping of keys", *map));
    std::vector<std::string> names;
    for (const auto& s : decl.specs()) names.push_back(s->name);
    for (const auto& e : map->entries) {
      if (std::find(skip.begin(), skip.end(), e.key) != skip.end()) continue;
      const std::string kp = join(path, e.key);
      const ParamSpec* spec = decl.find(e.key);
      if (!spec) {
        std::vector<std::string> all = names;
        all.insert(all.end(), skip.begin(), skip.end());
        std::string cause = fmt::format("unknown key '{}'", e.key);
        if (!owner.empty()) cause += " for " + owner;
        if (all.empty()) cause += " (it takes no parameters)";
        const std::string suggestion = did_you_mean(e.key, all);
        cause += suggestion.empty() ? no_match_hint : suggestion;
        fail(e.key_mark, kp, cause);
      }
      ParamValue v = convert(*e.value, *spec, kp);
      std::string err;
      if (!spec->IsValid(v, &err)) fail(e.value->mark, kp, err);
      given.emplace_back(spec, std::move(v));
    }
  }
  for (const auto& s : decl.specs()) {
    if (!s->required) continue;
    bool found = false;
    for (const auto& g : given) if (g.first == s.get()) found = true;
    if (!found) {
      std::string what = to_string(s->type);
      if (!s->description.empty()) what += ": " + s->description;
      fail(parent_mark, path, fmt::format("missing required key '{}' ({})", s->name, what));
    }
  }
  // Everything is valid: assign.
  for (const auto& s : decl.specs()) {
    const ParamValue* v = &s->default_value;
    for (const auto& g : given) if (g.first == s.get()) v = &g.second;
    if (s->assign) s->assign(*v);
  }
}

// ---- the core's own sections ---------------------------------------------------

struct MissionFields {
  std::vector<double> start;
  double start_yaw = 0;
  Matrix goals;
  double goal_tolerance = 0, yaw_tolerance = 0, max_speed = 0;
  double timeout = 0;
};

void declare_mission(ParameterDeclarer& p, MissionFields* f) {
  const MissionSpec d;
  p.add("start", &f->start, std::vector<double>{d.start_position.begin(), d.start_position.end()})
      .size(3).unit("m").describe("start position [x, y, z] (world frame, z up)");
  p.add("start_yaw", &f->start_yaw, d.start_yaw).unit("rad").describe("start heading (yaw)");
  p.add("goals", &f->goals, Matrix{}).required().size_range(1, -1).unit("m")
      .describe("goal poses in order: [x, y] (planar, z = 0), [x, y, z] or [x, y, z, yaw]");
  p.add("goal_tolerance", &f->goal_tolerance, d.goal_tolerance).positive().unit("m")
      .describe("a goal counts as reached within this distance (BOARR: 1 m)");
  p.add("yaw_tolerance", &f->yaw_tolerance, d.yaw_tolerance).positive().unit("rad")
      .describe("and, for a goal given with a yaw, within this heading error");
  p.add("max_speed", &f->max_speed, d.max_speed).positive().unit("m/s")
      .describe("speed limit (Reference::speed_limit)");
  p.add("timeout", &f->timeout, d.timeout).positive().unit("s").describe("give up after this much mission time");
}

void declare_run(ParameterDeclarer& p, RunSettings* r) {
  const RunSettings d;
  p.add("duration", &r->duration, d.duration).at_least(0).unit("s")
      .describe("run length in (simulated or wall) time; 0 = until the transport or mission ends");
  p.add("output", &r->output, d.output).describe("output folder (\"\" = none unless --output is given)");
  p.add("plots", &r->plots, d.plots).describe("make the PNG figures after a run");
  p.add("save_maps", &r->save_maps, d.save_maps).describe("write map snapshots into <output>/maps/");
  p.add("map_snapshot_period", &r->map_snapshot_period, d.map_snapshot_period).positive().unit("s")
      .describe("time between discovered-map snapshots");
  p.add("log_level", &r->log_level, d.log_level).choices({"debug", "info", "warn", "error"})
      .describe("least severe message printed");
  p.add("record", &r->record, d.record).choices({"auto", "mcap", "none"})
      .describe("MCAP recording <output>/run.mcap: auto = with a simulator transport, mcap = always, none = off");
}

void declare_foxglove(ParameterDeclarer& p, FoxgloveSettings* f) {
  const FoxgloveSettings d;
  p.add("port", &f->port, d.port).range(0, 65535).describe("TCP port of the Foxglove WebSocket server; 0 = any free port");
  p.add("address", &f->address, d.address).describe("address to bind (loopback unless allow_remote)");
  p.add("allow_remote", &f->allow_remote, d.allow_remote)
      .describe("allow an address that is not loopback (the server has no authentication)");
}

/// run.foxglove: a mapping (an empty one takes the defaults).
void parse_foxglove(const Entry& e, FoxgloveSettings* f) {
  if (!e.value->is_null() && !e.value->is_map()) fail(e.value->mark, "run.foxglove", type_error("a mapping", *e.value));
  ParameterDeclarer p;
  declare_foxglove(p, f);
  apply_declared(e.value, e.key_mark, "run.foxglove", p, "");
  f->enabled = true;
  std::array<unsigned char, 16> raw{};
  const bool v4 = inet_pton(AF_INET, f->address.c_str(), raw.data()) == 1;
  const bool v6 = !v4 && inet_pton(AF_INET6, f->address.c_str(), raw.data()) == 1;
  SourceMark at = e.key_mark;
  for (const auto& c : e.value->entries)
    if (c.key == "address") at = c.value->mark;
  if (!v4 && !v6)
    fail(at, "run.foxglove.address",
         fmt::format("'{}' is not an IPv4 or IPv6 address (e.g. 127.0.0.1, ::1)", f->address));
  const bool loopback = v4 ? raw[0] == 127 : (std::all_of(raw.begin(), raw.begin() + 15, [](unsigned char b) { return b == 0; }) && raw[15] == 1);
  if (!loopback && !f->allow_remote)
    fail(at, "run.foxglove.address",
         fmt::format("'{}' is not loopback: anyone who reaches it sees the run; set run.foxglove.allow_remote: true "
                     "to serve it anyway", f->address));
}

const std::vector<std::string>& top_level_keys() {
  static const std::vector<std::string> k = {"plugin_paths", "controller", "dynamics", "sampler", "smoother", "parameterization",
                                             "costs", "world", "map", "transport", "reference", "mission",
                                             "run"};
  return k;
}

// ---- instances -----------------------------------------------------------------

struct Ctx {
  std::string file;
  std::string dir;
};

/// Parses `{plugin: P, params: {...}}` (and name, weight for costs).
InstanceConfig parse_instance(const NodePtr& value, const SourceMark& mark, const std::string& role,
                              const std::string& path, const std::string& default_plugin, bool is_cost,
                              std::size_t cost_index) {
  InstanceConfig inst;
  inst.role = role;
  inst.name = role;
  inst.mark = mark;
  inst.key_path = path;
  inst.present = true;
  if (value && !value->is_null() && !value->is_map()) {
    fail(value->mark, path, type_error("a mapping {plugin: NAME, params: {...}}", *value));
  }
  ParameterDeclarer decl;
  std::string plugin, name;
  double weight = 1.0;
  auto pb = decl.add("plugin", &plugin, default_plugin).describe("plugin name as listed by mppi_plugins");
  if (default_plugin.empty()) pb.required();
  if (is_cost) {
    decl.add("name", &name, std::string()).describe("instance name (default: the plugin name)");
    decl.add("weight", &weight, 1.0).at_least(0.0).describe("multiplies the cost");
  }
  const bool decorated = role == "transport" || role == "map" || role == "world";
  apply_declared(value, mark, path, decl, "", decorated ? std::vector<std::string>{"params", "decorators"}
                                                       : std::vector<std::string>{"params"},
                 is_cost ? "; a cost takes plugin, name, weight and params (plugin parameters go under 'params:')"
                         : "; an instance takes plugin and params (plugin parameters go under 'params:')");
  if (plugin.empty()) {
    const Entry* e = value && value->is_map() ? value->find("plugin") : nullptr;
    fail(e ? e->value->mark : mark, join(path, "plugin"), "the plugin name is empty");
  }
  inst.plugin = plugin;
  inst.weight = weight;
  if (is_cost) {
    inst.name = name.empty() ? plugin : name;
    const Entry* ne = value && value->is_map() ? value->find("name") : nullptr;
    const bool numeric = std::all_of(inst.name.begin(), inst.name.end(),
                                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
    if (inst.name.find('.') != std::string::npos || numeric) {
      fail(ne ? ne->value->mark : mark, index_path("costs", cost_index),
           fmt::format("cost name '{}' must not contain '.' nor be a number (names address costs in --set)",
                       inst.name));
    }
    inst.key_path = join("costs", inst.name);
  }
  if (value && value->is_map()) {
    if (const Entry* pe = value->find("params")) {
      if (!pe->value->is_null() && !pe->value->is_map()) {
        fail(pe->value->mark, join(inst.key_path, "params"), type_error("a mapping of parameters", *pe->value));
      }
      if (pe->value->is_map()) {
        auto p = std::make_shared<ParamsNode>();
        p->node = pe->value;
        p->mark = pe->key_mark;
        inst.params = p;
      }
    }
    if (const Entry* de = decorated ? value->find("decorators") : nullptr) {
      const std::string dp = join(path, "decorators");
      if (!de->value->is_seq() && !de->value->is_null())
        fail(de->value->mark, dp, type_error("a list of instances [{plugin: P, params: {...}}, ...]", *de->value));
      for (std::size_t i = 0; i < de->value->items.size(); ++i) {
        const NodePtr& item = de->value->items[i];
        if (!item->is_map()) fail(item->mark, index_path(dp, i), type_error("a mapping {plugin: P, params: {...}}", *item));
        inst.decorators.push_back(parse_instance(item, item->mark, role + "_decorator", index_path(dp, i), "", false, 0));
      }
    }
  }
  return inst;
}

InstanceConfig default_instance(const std::string& role, const std::string& plugin, const SourceMark& mark) {
  InstanceConfig inst;
  inst.role = role;
  inst.name = role;
  inst.plugin = plugin;
  inst.mark = mark;
  inst.key_path = role;
  inst.present = !plugin.empty();
  return inst;
}

std::vector<std::string> parse_plugin_paths(const Entry& e, const Ctx& ctx) {
  std::vector<const Node*> items;
  if (e.value->is_scalar()) items.push_back(e.value.get());
  else if (e.value->is_seq()) for (const auto& i : e.value->items) items.push_back(i.get());
  else if (!e.value->is_null()) fail(e.value->mark, "plugin_paths", type_error("a list of folders or files", *e.value));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const Node& n = *items[i];
    const std::string kp = e.value->is_seq() ? index_path("plugin_paths", i) : "plugin_paths";
    std::string s;
    if (!as_string(n, &s) || s.empty()) fail(n.mark, kp, type_error("a folder or library path (string)", n));
    fs::path p(s);
    if (p.is_relative()) p = fs::path(ctx.dir) / p;
    p = p.lexically_normal();
    std::error_code ec;
    if (!fs::exists(p, ec)) {
      fail(n.mark, kp, fmt::format("plugin path '{}' does not exist (relative paths are resolved against the "
                                   "YAML file's folder {})", p.string(), ctx.dir));
    }
    out.push_back(p.string());
  }
  return out;
}

void check_section_type(const Entry& e) {
  if (!e.value->is_null() && !e.value->is_map()) fail(e.value->mark, e.key, type_error("a mapping", *e.value));
}

// ---- overrides -----------------------------------------------------------------

void reset_marks(const NodePtr& n, const SourceMark& m, int depth = 0) {
  if (depth > 4096) return;
  n->mark = m;
  for (auto& c : n->items) reset_marks(c, m, depth + 1);
  for (auto& e : n->entries) { e.key_mark = m; reset_marks(e.value, m, depth + 1); }
}

std::string cost_item_name(const Node& item) {
  if (!item.is_map()) return "";
  if (const Entry* n = item.find("name"); n && n->value->is_scalar()) return n->value->value;
  if (const Entry* p = item.find("plugin"); p && p->value->is_scalar()) return p->value->value;
  return "";
}

void apply_override(NodePtr& root, const std::string& text) {
  const std::size_t eq = text.find('=');
  std::string path = eq == std::string::npos ? text : text.substr(0, eq);
  while (!path.empty() && std::isspace(static_cast<unsigned char>(path.back()))) path.pop_back();
  while (!path.empty() && std::isspace(static_cast<unsigned char>(path.front()))) path.erase(0, 1);
  const SourceMark mark{"--set " + path, 0, 0};
  if (eq == std::string::npos || path.empty()) {
    fail(SourceMark{"--set " + text, 0, 0}, "",
         "expected KEY.PATH=VALUE, e.g. --set controller.rollouts=1000 or --set costs.navigation.weight=2");
  }
  const bool control = std::any_of(path.begin(), path.end(), [](char c) {
    return static_cast<unsigned char>(c) < 0x20 || c == 0x7F;
  });
  if (control || !yaml::valid_utf8(path)) {
    fail(SourceMark{"--set", 0, 0}, "", "the key path contains control characters or is not valid UTF-8");
  }
  std::vector<std::string> segs;
  {
    std::size_t b = 0;
    while (true) {
      const std::size_t d = path.find('.', b);
      segs.push_back(path.substr(b, d == std::string::npos ? std::string::npos : d - b));
      if (d == std::string::npos) break;
      b = d + 1;
    }
  }
  for (const auto& s : segs) {
    if (s.empty()) fail(mark, path, "empty key in the path (two dots, or a leading or trailing dot)");
  }
  // Parsed as the value of a one-key mapping: a bare "[..." document confuses yaml-cpp.
  NodePtr holder;
  try {
    holder = yaml::parse("v: " + text.substr(eq + 1) + "\n", mark.file);
  } catch (const ConfigError& e) {
    fail(mark, path, e.cause());
  }
  if (!holder->is_map() || holder->entries.size() != 1 || holder->entries[0].key != "v") {
    fail(mark, path, "the value must be a single YAML value (a scalar, or a list or mapping in flow style [..] {..})");
  }
  NodePtr value = holder->entries[0].value;
  reset_marks(value, mark);

  if (!root || root->is_null()) root = yaml::make_map(root ? root->mark : mark);
  if (!root->is_map()) fail(mark, path, "the document is not a mapping");
  root = yaml::clone(root);
  NodePtr* cur = &root;
  std::string walked;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const std::string& seg = segs[i];
    const bool last = i + 1 == segs.size();
    if ((*cur)->is_null()) *cur = yaml::make_map(mark);
    Node& n = **cur;
    if (n.is_map()) {
      Entry* e = n.find(seg);
      if (!e) {
        n.entries.push_back(Entry{seg, mark, last ? value : yaml::make_map(mark), false});
        if (last) return;
        cur = &n.entries.back().value;
      } else {
        e->merged = false;
        if (last) { e->value = value; return; }
        e->value = yaml::clone(e->value);
        cur = &e->value;
      }
    } else if (n.is_seq()) {
      long idx = -1;
      if (walked == "costs") {
        for (std::size_t j = 0; j < n.items.size(); ++j) {
          if (cost_item_name(*n.items[j]) == seg) { idx = static_cast<long>(j); break; }
        }
      }
      const bool digits = seg.size() < 9 && std::all_of(seg.begin(), seg.end(), [](char c) {
        return std::isdigit(static_cast<unsigned char>(c));
      });
      if (idx < 0 && digits && std::stol(seg) < static_cast<long>(n.items.size())) idx = std::stol(seg);
      if (idx < 0) {
        if (walked == "costs") {
          std::vector<std::string> names;
          for (const auto& it : n.items) names.push_back(cost_item_name(*it));
          std::string list;
          for (const auto& nm : names) list += (list.empty() ? "" : ", ") + nm;
          fail(mark, join(walked, seg),
               fmt::format("no cost named '{}' (costs: {}; or use an index 0..{}){}", seg, list,
                           n.items.size() - 1, did_you_mean(seg, names)));
        }
        fail(mark, join(walked, seg),
             fmt::format("'{}' is not an index of '{}' (it has {} entries)", seg, walked, n.items.size()));
      }
      if (last) { n.items[static_cast<std::size_t>(idx)] = value; return; }
      n.items[static_cast<std::size_t>(idx)] = yaml::clone(n.items[static_cast<std::size_t>(idx)]);
      cur = &n.items[static_cast<std::size_t>(idx)];
    } else {
      fail(mark, join(walked, seg),
           fmt::format("cannot set '{}': '{}' holds {}, not a mapping", path, walked, yaml::describe(n)));
    }
    walked = join(walked, seg);
  }
}

// ---- the whole document --------------------------------------------------------

PipelineConfig build(const NodePtr& root, const Ctx& ctx) {
  PipelineConfig cfg;
  cfg.file = ctx.file;
  cfg.dir = ctx.dir;
  const SourceMark root_mark = root->mark;
  if (!root->is_null() && !root->is_map()) {
    fail(root_mark, "", type_error("a mapping of sections (controller, dynamics, costs, ...) at the top level", *root));
  }
  const Node empty_map = [] { Node n; n.kind = Node::Kind::kMap; return n; }();
  const Node& top = root->is_map() ? *root : empty_map;

  // Unknown top-level keys first, in document order.
  for (const auto& e : top.entries) {
    const auto& keys = top_level_keys();
    if (std::find(keys.begin(), keys.end(), e.key) == keys.end()) {
      fail(e.key_mark, e.key, fmt::format("unknown key '{}'{}", e.key, did_you_mean(e.key, keys)));
    }
  }

  // Defaulted sections are in no line of the file: their mark names the file only.
  const SourceMark file_mark{root_mark.file, 0, 0};
  cfg.sampler = default_instance("sampler", "gaussian", file_mark);
  cfg.smoother = default_instance("smoother", "none", file_mark);
  cfg.parameterization = default_instance("parameterization", "", file_mark);
  cfg.transport = default_instance("transport", "model_sim", file_mark);
  cfg.world = default_instance("world", "", file_mark);
  cfg.map = default_instance("map", "", file_mark);
  cfg.reference = default_instance("reference", "", file_mark);
  bool have_dynamics = false, have_costs = false;

  for (const auto& e : top.entries) {
    const std::string& k = e.key;
    if (k == "plugin_paths") {
      cfg.plugin_paths = parse_plugin_paths(e, ctx);
    } else if (k == "controller") {
      check_section_type(e);
      ParameterDeclarer p;
      cfg.controller.declare(p);
      apply_declared(e.value, e.key_mark, k, p, "");
      std::string err;
      if (!cfg.controller.IsValid(&err)) fail(e.key_mark, k, err);
    } else if (k == "mission") {
      check_section_type(e);
      MissionFields f;
      ParameterDeclarer p;
      declare_mission(p, &f);
      // Goals are poses: check each row's size before the generic matrix checks.
      if (const Entry* g = e.value->is_map() ? e.value->find("goals") : nullptr; g && g->value->is_seq()) {
        for (std::size_t r = 0; r < g->value->items.size(); ++r) {
          const Node& row = *g->value->items[r];
          if (row.is_seq() && (row.items.size() < 2 || row.items.size() > 4)) {
            fail(row.mark, index_path("mission.goals", r),
                 fmt::format("expected [x, y], [x, y, z] or [x, y, z, yaw], got {} values", row.items.size()));
          }
        }
      }
      apply_declared(e.value, e.key_mark, k, p, "");
      MissionSpec& m = cfg.mission;
      for (int i = 0; i < 3; ++i) m.start_position[i] = f.start[i];
      m.start_yaw = f.start_yaw;
      m.goals.clear();
      for (const auto& row : f.goals) {
        MissionGoal g;
        g.position = {row[0], row[1], row.size() > 2 ? row[2] : 0.0};
        g.has_yaw = row.size() > 3;
        g.yaw = g.has_yaw ? row[3] : 0.0;
        m.goals.push_back(g);
      }
      m.goal_tolerance = f.goal_tolerance;
      m.yaw_tolerance = f.yaw_tolerance;
      m.max_speed = f.max_speed;
      m.timeout = f.timeout;
      cfg.has_mission = true;
    } else if (k == "run") {
      check_section_type(e);
      ParameterDeclarer p;
      declare_run(p, &cfg.run);
      apply_declared(e.value, e.key_mark, k, p, "", {"foxglove"});
      if (e.value->is_map())
        for (const auto& sub : e.value->entries)
          if (sub.key == "foxglove") parse_foxglove(sub, &cfg.run.foxglove);
    } else if (k == "dynamics") {
      cfg.dynamics = parse_instance(e.value, e.key_mark, k, k, "", false, 0);
      have_dynamics = true;
    } else if (k == "sampler") {
      cfg.sampler = parse_instance(e.value, e.key_mark, k, k, "gaussian", false, 0);
    } else if (k == "smoother") {
      cfg.smoother = parse_instance(e.value, e.key_mark, k, k, "none", false, 0);
    } else if (k == "parameterization") {
      cfg.parameterization = parse_instance(e.value, e.key_mark, k, k, "direct", false, 0);
    } else if (k == "transport") {
      cfg.transport = parse_instance(e.value, e.key_mark, k, k, "model_sim", false, 0);
    } else if (k == "reference") {
      cfg.reference = parse_instance(e.value, e.key_mark, k, k, "", false, 0);
    } else if (k == "world") {
      cfg.world = parse_instance(e.value, e.key_mark, k, k, "", false, 0);
    } else if (k == "map") {
      cfg.map = parse_instance(e.value, e.key_mark, k, k, "", false, 0);
    } else if (k == "costs") {
      if (!e.value->is_seq()) {
        fail(e.value->is_null() ? e.key_mark : e.value->mark, k,
             type_error("a list of cost instances [{name: N, plugin: P, weight: W, params: {...}}, ...]", *e.value));
      }
      if (e.value->items.empty()) fail(e.value->mark, k, "at least one cost is required");
      for (std::size_t i = 0; i < e.value->items.size(); ++i) {
        const NodePtr& item = e.value->items[i];
        if (!item->is_map()) {
          fail(item->mark, index_path(k, i), type_error("a mapping {name: N, plugin: P, weight: W, params: {...}}", *item));
        }
        InstanceConfig c = parse_instance(item, item->mark, "cost", index_path(k, i), "", true, i);
        for (const auto& prev : cfg.costs) {
          if (prev.name == c.name) {
            const Entry* ne = item->find("name");
            fail(ne ? ne->value->mark : item->mark, index_path(k, i),
                 fmt::format("duplicate cost name '{}' (first at line {}); give each cost a distinct 'name'", c.name,
                             prev.mark.line));
          }
        }
        cfg.costs.push_back(std::move(c));
      }
      have_costs = true;
    }
  }
  if (!have_dynamics) {
    fail(root_mark, "dynamics", "missing required key 'dynamics' ({plugin: NAME, params: {...}}: the prediction model)");
  }
  if (!have_costs) {
    fail(root_mark, "costs", "missing required key 'costs' (a list of {name: N, plugin: P, weight: W, params: {...}})");
  }
  // A mission without a reference provider is tracked goal by goal.
  if (cfg.has_mission && !cfg.reference.present) cfg.reference = default_instance("reference", "goal_sequence", file_mark);
  cfg.effective_yaml = root->is_null() ? std::string("{}\n") : yaml::emit_yaml(*root);
  cfg.effective_json = root->is_null() ? std::string("{}") : yaml::emit_json(*root);
  return cfg;
}

}  // namespace

PipelineConfig parse_pipeline(const std::string& text, const std::string& filename,
                              const std::vector<std::string>& overrides) {
  Ctx ctx;
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(filename.empty() ? std::string("pipeline.yaml") : filename), ec);
  if (ec) abs = fs::path(filename);
  abs = abs.lexically_normal();
  ctx.file = abs.string();
  ctx.dir = abs.parent_path().string();
  NodePtr root = yaml::parse(text, filename);
  for (const auto& o : overrides) apply_override(root, o);
  return build(root, ctx);
}

PipelineConfig load_pipeline(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  const SourceMark m{path, 0, 0};
  if (fs::is_directory(path, ec)) fail(m, "", "is a folder, not a pipeline YAML file; give the .yaml file");
  if (!fs::exists(path, ec)) fail(m, "", "file not found; check the path (relative paths start at the current folder)");
  std::string text, why;
  if (!read_regular_file(path, kMaxConfigFileBytes, "pipeline file", &text, &why)) {
    // why starts with "<path>: "; the mark names the file already.
    const std::string prefix = path + ": ";
    fail(m, "", why.compare(0, prefix.size(), prefix) == 0 ? why.substr(prefix.size()) : why);
  }
  return parse_pipeline(text, path, overrides);
}

InstanceConfig make_instance(const std::string& role, const std::string& key_path, const std::string& plugin,
                             const std::string& params_yaml) {
  InstanceConfig inst;
  inst.role = role;
  inst.name = role;
  inst.plugin = plugin;
  inst.key_path = key_path;
  inst.mark = SourceMark{key_path, 0, 0};
  inst.present = true;
  if (!params_yaml.empty()) {
    NodePtr n = yaml::parse(params_yaml, key_path);
    if (!n->is_null() && !n->is_map()) fail(n->mark, join(key_path, "params"), type_error("a mapping of parameters", *n));
    if (n->is_map()) {
      auto p = std::make_shared<ParamsNode>();
      p->node = n;
      p->mark = n->mark;
      inst.params = p;
    }
  }
  return inst;
}

ParamValue parse_parameter_value(const ParamSpec& spec, const std::string& yaml_text, const std::string& name) {
  NodePtr n = yaml::parse(yaml_text, name);
  ParamValue v = convert(*n, spec, name);
  std::string why;
  if (!spec.IsValid(v, &why)) fail(n->mark, name, why);
  return v;
}

void apply_parameters(const InstanceConfig& inst, const ParameterDeclarer& declared) {
  const std::string path = join(inst.key_path.empty() ? inst.role : inst.key_path, "params");
  const std::string owner = fmt::format("plugin '{}'", inst.plugin);
  if (inst.params) {
    apply_declared(inst.params->node, inst.params->mark, path, declared, owner);
  } else {
    apply_declared(nullptr, inst.mark, path, declared, owner);
  }
}

std::vector<ParamSpec> core_section_specs(const std::string& section) {
  ParameterDeclarer p;
  ControllerSettings c;
  MissionFields f;
  RunSettings r;
  if (section == "controller") c.declare(p);
  else if (section == "mission") declare_mission(p, &f);
  else if (section == "run") declare_run(p, &r);
  else return {};
  std::vector<ParamSpec> out;
  for (const auto& s : p.specs()) {
    ParamSpec copy = *s;
    copy.assign = nullptr;
    out.push_back(std::move(copy));
  }
  return out;
}

}  // namespace mppi
