// yaml_tree.cpp - builds mppi::yaml::Node trees from yaml-cpp parser events.
#include "yaml_tree.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>
#include <yaml-cpp/eventhandler.h>

namespace mppi {
namespace yaml {

// Valid UTF-8 (no overlong forms, no surrogates): YAML text is Unicode, and
// yaml-cpp's emitter cannot write anything else back.
bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    int n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) { ++i; continue; }
    if ((c & 0xE0) == 0xC0) { n = 1; cp = c & 0x1F; }
    else if ((c & 0xF0) == 0xE0) { n = 2; cp = c & 0x0F; }
    else if ((c & 0xF8) == 0xF0) { n = 3; cp = c & 0x07; }
    else return false;
    for (int k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const unsigned char d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    if ((n == 1 && cp < 0x80) || (n == 2 && cp < 0x800) || (n == 3 && cp < 0x10000) || cp > 0x10FFFF ||
        (cp >= 0xD800 && cp <= 0xDFFF)) {
      return false;
    }
    i += static_cast<std::size_t>(n) + 1;
  }
  return true;
}

namespace {

// The first ASCII control character (below 0x20, or DEL) in s, -1 if none;
// tab and line feed count as ordinary text when allow_tab_lf.
int first_control_char(const std::string& s, bool allow_tab_lf) {
  for (const char ch : s) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if (allow_tab_lf && (u == '\t' || u == '\n')) continue;
    if (u < 0x20 || u == 0x7F) return u;
  }
  return -1;
}

constexpr std::uint64_t kMaxExpandedNodes = 1u << 20;  // ~1 M nodes after alias expansion

SourceMark to_mark(const std::string& file, const YAML::Mark& m) {
  SourceMark s;
  s.file = file;
  if (m.is_null() || m.line < 0) return s;
  s.line = m.line + 1;
  s.column = m.column + 1;
  return s;
}

bool is_key_like_line(const std::string& text, std::size_t begin, std::size_t end) {
  // "  some_key: value" or "- key:" : an identifier followed by ':' and a blank or end.
  std::size_t i = begin;
  while (i < end && (text[i] == ' ' || text[i] == '\t')) ++i;
  if (i < end && text[i] == '-') {
    ++i;
    while (i < end && text[i] == ' ') ++i;
  }
  const std::size_t start = i;
  while (i < end && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_' || text[i] == '-'))
    ++i;
  if (i == start) return false;
  if (i < end && text[i] == ':') return i + 1 >= end || text[i + 1] == ' ' || text[i + 1] == '\t' ||
                                      text[i + 1] == '\r';
  return false;
}

class Builder : public YAML::EventHandler {
 public:
  Builder(const std::string& text, const std::string& file) : text_(text), file_(file) {}

  NodePtr root() const { return root_; }
  std::string path() const {
    std::string p;
    for (const auto& f : stack_) {
      if (f.node->is_map()) {
        if (!f.have_key) continue;
        if (!p.empty()) p += '.';
        p += f.key;
      } else {
        p += fmt::format("[{}]", f.node->items.size());
      }
    }
    return p;
  }

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (documents_++ > 0) {
      throw ConfigError(to_mark(file_, mark), "",
                        "a second YAML document ('---') is not supported; keep one document per file");
    }
  }
  void OnDocumentEnd() override {}

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    auto n = std::make_shared<Node>();
    n->mark = to_mark(file_, mark);
    // An empty value ("key:" then a newline) gets the next token's mark:
    // report such nulls at their key instead.
    if (!stack_.empty() && stack_.back().node->is_map() && stack_.back().have_key &&
        stack_.back().key_mark.line != n->mark.line) {
      n->mark = stack_.back().key_mark;
    }
    add(n, anchor);
  }

  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    auto it = anchors_.find(anchor);
    if (it == anchors_.end()) {
      throw ConfigError(to_mark(file_, mark), path(), "alias to an unknown anchor");
    }
    add(it->second, 0);
  }

  void OnScalar(const YAML::Mark& mark, const std::string& tag, YAML::anchor_t anchor,
                const std::string& value) override {
    auto n = std::make_shared<Node>();
    n->kind = Node::Kind::kScalar;
    n->mark = to_mark(file_, mark);
    n->value = value;
    if (!valid_utf8(value)) throw ConfigError(n->mark, path(), "text is not valid UTF-8; save the file as UTF-8");
    const bool is_key = !stack_.empty() && stack_.back().node->is_map() && !stack_.back().have_key;
    // Keys: no control character at all. Values may hold tabs and line feeds
    // (block scalars), no other: a NUL, CR or escape byte is never meant, and
    // would not survive the effective YAML.
    if (const int u = first_control_char(value, /*allow_tab_lf=*/!is_key); u >= 0) {
      if (is_key) throw ConfigError(n->mark, path(), "a key contains control characters; keys must be plain names");
      throw ConfigError(n->mark, path(), fmt::format("a value contains the control character 0x{:02X}; remove it", u));
    }
    n->plain = !(tag == "!" || tag == "tag:yaml.org,2002:str" || tag == "!!str");
    if (tag == "!") check_quote(mark);
    add(n, anchor);
  }

  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    check_not_key(mark, "a list");
    auto n = std::make_shared<Node>();
    n->kind = Node::Kind::kSequence;
    n->mark = to_mark(file_, mark);
    push(n, anchor);
  }
  void OnSequenceEnd() override { pop(); }

  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    check_not_key(mark, "a mapping");
    auto n = std::make_shared<Node>();
    n->kind = Node::Kind::kMap;
    n->mark = to_mark(file_, mark);
    push(n, anchor);
  }
  void OnMapEnd() override {
    apply_merges(stack_.back());
    pop();
  }

 private:
  struct Frame {
    NodePtr node;
    YAML::anchor_t anchor = 0;
    YAML::Mark start;
    bool have_key = false;
    std::string key;
    SourceMark key_mark;
    std::vector<std::pair<NodePtr, SourceMark>> merges;  // values of `<<` keys
    std::unordered_map<std::string, int> key_lines;        // explicit keys -> line (duplicates)
  };

  void check_not_key(const YAML::Mark& mark, const char* what) {
    if (!stack_.empty() && stack_.back().node->is_map() && !stack_.back().have_key) {
      throw ConfigError(to_mark(file_, mark), path(),
                        fmt::format("{} used as a mapping key; keys must be plain names", what));
    }
  }

  void push(const NodePtr& n, YAML::anchor_t anchor) {
    Frame f;
    f.node = n;
    f.anchor = anchor;
    stack_.push_back(std::move(f));
  }

  void pop() {
    Frame f = std::move(stack_.back());
    stack_.pop_back();
    std::uint64_t total = 1;
    if (f.node->is_seq()) {
      for (const auto& c : f.node->items) total += c->expanded;
    } else {
      for (const auto& e : f.node->entries) total += e.value->expanded;
    }
    f.node->expanded = total;
    add(f.node, f.anchor);
  }

  // Aliases re-add a whole subtree: its `expanded` count is added to the parent's.
  void add(const NodePtr& n, YAML::anchor_t anchor) {
    if (anchor != 0) anchors_[anchor] = n;
    if (n->expanded > kMaxExpandedNodes) {
      throw ConfigError(n->mark, path(), "the document expands to more than a million nodes (aliases)");
    }
    if (stack_.empty()) {
      root_ = n;
      return;
    }
    Frame& top = stack_.back();
    if (top.node->is_seq()) {
      top.node->items.push_back(n);
      return;
    }
    if (!top.have_key) {
      if (!n->is_scalar()) {
        throw ConfigError(n->mark, path(), "a null or empty mapping key; write 'name: value'");
      }
      top.have_key = true;
      top.key = n->value;
      top.key_mark = n->mark;
      return;
    }
    top.have_key = false;
    if (top.key == "<<" ) {
      top.merges.emplace_back(n, top.key_mark);
      return;
    }
    const auto [it, inserted] = top.key_lines.emplace(top.key, top.key_mark.line);
    if (!inserted) {
      std::string p = path();
      p += p.empty() ? top.key : "." + top.key;
      throw ConfigError(top.key_mark, p,
                        fmt::format("duplicate key '{}' (first defined at line {}); remove one of them", top.key,
                                    it->second));
    }
    top.node->entries.push_back(Entry{top.key, top.key_mark, n, false});
  }

  void apply_merges(Frame& f) {
    // Explicit keys win over merged ones; earlier merge sources win over later ones.
    for (const auto& [src, key_mark] : f.merges) {
      std::vector<NodePtr> sources;
      if (src->is_map()) {
        sources.push_back(src);
      } else if (src->is_seq()) {
        for (const auto& s : src->items) sources.push_back(s);
      }
      if (sources.empty()) {
        throw ConfigError(key_mark, path(), "'<<' must be followed by a mapping or a list of mappings");
      }
      for (const auto& s : sources) {
        if (!s->is_map()) {
          throw ConfigError(s->mark, path(), "'<<' must be followed by a mapping or a list of mappings");
        }
        for (const auto& e : s->entries) {
          if (!f.key_lines.emplace(e.key, 0).second) continue;  // explicit (or earlier merged) key wins
          Entry copy = e;
          copy.merged = true;
          f.node->entries.push_back(copy);
        }
      }
    }
  }

  // yaml-cpp 0.7 lets an unterminated quote swallow the rest of the file.
  void check_quote(const YAML::Mark& mark) {
    if (mark.pos < 0 || static_cast<std::size_t>(mark.pos) >= text_.size()) return;
    const std::size_t open = static_cast<std::size_t>(mark.pos);
    const char q = text_[open];
    if (q != '"' && q != '\'') return;
    std::size_t i = open + 1;
    std::size_t close = std::string::npos;
    while (i < text_.size()) {
      const char c = text_[i];
      if (q == '"' && c == '\\') { i += 2; continue; }
      if (c == q) {
        if (q == '\'' && i + 1 < text_.size() && text_[i + 1] == '\'') { i += 2; continue; }
        close = i;
        break;
      }
      ++i;
    }
    const SourceMark at = to_mark(file_, mark);
    if (close == std::string::npos) {
      throw ConfigError(at, path(),
                        fmt::format("unterminated quoted string (no closing {} before the end of the file); "
                                    "add the closing quote", q));
    }
    // A string that runs over lines which look like keys lost its closing quote.
    std::size_t line_start = text_.find('\n', open);
    int line = at.line;
    while (line_start != std::string::npos && line_start < close) {
      ++line;
      const std::size_t b = line_start + 1;
      std::size_t e = text_.find('\n', b);
      if (e == std::string::npos) e = text_.size();
      if (is_key_like_line(text_, b, std::min(e, close))) {
        throw ConfigError(at, path(),
                          fmt::format("quoted string runs on over line {} which looks like a key; "
                                      "is a closing {} missing?", line, q));
      }
      line_start = text_.find('\n', b);
    }
  }

  const std::string& text_;
  std::string file_;
  std::vector<Frame> stack_;
  std::map<YAML::anchor_t, NodePtr> anchors_;
  NodePtr root_;
  int documents_ = 0;
};

bool all_of(const std::string& s, std::size_t from, bool (*pred)(char)) {
  if (from >= s.size()) return false;
  for (std::size_t i = from; i < s.size(); ++i) if (!pred(s[i])) return false;
  return true;
}
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_hex(char c) { return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }
bool is_oct(char c) { return c >= '0' && c <= '7'; }

bool is_float_text(const std::string& s) {
  // [-+]? ( \.[0-9]+ | [0-9]+ ( \. [0-9]* )? ) ( [eE] [-+]? [0-9]+ )?
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && is_digit(s[i])) { ++i; ++digits; }
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) { ++i; ++digits; }
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    std::size_t ed = 0;
    while (i < s.size() && is_digit(s[i])) { ++i; ++ed; }
    if (ed == 0) return false;
  }
  return i == s.size();
}

}  // namespace

const Entry* Node::find(const std::string& key) const {
  for (const auto& e : entries) if (e.key == key) return &e;
  return nullptr;
}
Entry* Node::find(const std::string& key) {
  for (auto& e : entries) if (e.key == key) return &e;
  return nullptr;
}

Scalar resolve(const Node& n) {
  Scalar r;
  if (n.is_null()) return r;
  r.type = ScalarType::kString;
  if (!n.is_scalar() || !n.plain) return r;
  const std::string& s = n.value;
  if (s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL") {
    r.type = ScalarType::kNull;
    return r;
  }
  static const char* kTrue[] = {"true", "True", "TRUE", "yes", "Yes", "YES", "on", "On", "ON"};
  static const char* kFalse[] = {"false", "False", "FALSE", "no", "No", "NO", "off", "Off", "OFF"};
  for (const char* t : kTrue) if (s == t) { r.type = ScalarType::kBool; r.b = true; return r; }
  for (const char* f : kFalse) if (s == f) { r.type = ScalarType::kBool; r.b = false; return r; }
  // integers: decimal, 0x hex, 0o octal
  {
    std::size_t i = (s[0] == '-' || s[0] == '+') ? 1 : 0;
    const bool neg = s[0] == '-';
    int base = 10;
    std::size_t start = i;
    if (s.size() > i + 2 && s[i] == '0' && (s[i + 1] == 'x' || s[i + 1] == 'o')) {
      base = s[i + 1] == 'x' ? 16 : 8;
      start = i + 2;
    }
    const bool ok = base == 16 ? all_of(s, start, is_hex) : base == 8 ? all_of(s, start, is_oct)
                                                                      : all_of(s, start, is_digit);
    if (ok) {
      std::uint64_t mag = 0;
      auto res = std::from_chars(s.data() + start, s.data() + s.size(), mag, base);
      const std::uint64_t limit = neg ? (std::uint64_t{1} << 63) : (std::uint64_t{1} << 63) - 1;
      if (res.ec == std::errc() && mag <= limit) {
        r.type = ScalarType::kInt;
        r.i = neg ? static_cast<std::int64_t>(0 - mag) : static_cast<std::int64_t>(mag);
        return r;
      }
      if (base == 10) {
        r.type = ScalarType::kDouble;
        r.int_overflow = true;
        r.d = std::strtod(s.c_str(), nullptr);
        return r;
      }
      r.type = ScalarType::kString;
      r.int_overflow = true;
      return r;
    }
  }
  if (is_float_text(s)) {
    double d = 0;
    const char* b = s.data() + (s[0] == '+' ? 1 : 0);
    auto res = std::from_chars(b, s.data() + s.size(), d);
    if (res.ec == std::errc() || res.ec == std::errc::result_out_of_range) {
      if (res.ec == std::errc::result_out_of_range) d = std::strtod(s.c_str(), nullptr);
      r.type = ScalarType::kDouble;
      r.d = d;
      return r;
    }
  }
  {
    std::size_t i = (s[0] == '-' || s[0] == '+') ? 1 : 0;
    const std::string rest = s.substr(i);
    if (rest == ".inf" || rest == ".Inf" || rest == ".INF") {
      r.type = ScalarType::kDouble;
      r.d = s[0] == '-' ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
      return r;
    }
    if (i == 0 && (s == ".nan" || s == ".NaN" || s == ".NAN")) {
      r.type = ScalarType::kDouble;
      r.d = std::numeric_limits<double>::quiet_NaN();
      return r;
    }
  }
  return r;
}

std::string describe(const Node& n) {
  switch (n.kind) {
    case Node::Kind::kNull: return "null";
    case Node::Kind::kSequence: return "list";
    case Node::Kind::kMap: return "mapping";
    case Node::Kind::kScalar: break;
  }
  std::string shown = n.value.size() > 40 ? n.value.substr(0, 37) + "..." : n.value;
  for (auto& c : shown) if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  const Scalar s = resolve(n);
  switch (s.type) {
    case ScalarType::kNull: return "null";
    case ScalarType::kBool: return fmt::format("bool {}", shown);
    case ScalarType::kInt: return fmt::format("int {}", shown);
    case ScalarType::kDouble: return fmt::format(s.int_overflow ? "integer {} (too large)" : "double {}", shown);
    case ScalarType::kString: break;
  }
  return fmt::format("string '{}'", shown);
}

NodePtr parse(const std::string& text, const std::string& filename) {
  std::istringstream in(text);
  Builder b(text, filename);
  try {
    YAML::Parser parser(in);
    while (parser.HandleNextDocument(b)) {
    }
  } catch (const YAML::Exception& e) {
    std::string hint;
    const std::string& m = e.msg;
    if (m.find("illegal map value") != std::string::npos || m.find("end of map not found") != std::string::npos)
      hint = "; check the indentation, and quote values that contain ': '";
    else if (m.find("end of sequence flow") != std::string::npos) hint = "; a closing ']' is missing";
    else if (m.find("end of map flow") != std::string::npos) hint = "; a closing '}' is missing";
    else if (m.find("block sequence") != std::string::npos) hint = "; check the indentation of the '-' items";
    else if (m.find("tab") != std::string::npos) hint = "; indent with spaces, not tabs";
    // A tab in the indentation of the error's line (or the one before) is the usual cause.
    for (int l = e.mark.line - 1; l <= e.mark.line && e.mark.line >= 0; ++l) {
      if (l < 0) continue;
      std::size_t pos = 0;
      for (int k = 0; k < l && pos != std::string::npos; ++k) {
        pos = text.find('\n', pos);
        if (pos != std::string::npos) ++pos;
      }
      if (pos == std::string::npos) continue;
      while (pos < text.size() && (text[pos] == ' ' || text[pos] == '\t')) {
        if (text[pos] == '\t') { hint = "; indent with spaces, not tabs"; break; }
        ++pos;
      }
    }
    throw ConfigError(to_mark(filename, e.mark), b.path(), "YAML syntax error: " + m + hint);
  }
  NodePtr root = b.root();
  if (!root) {
    root = std::make_shared<Node>();
    root->mark = SourceMark{filename, 1, 1};
  }
  return root;
}

NodePtr clone(const NodePtr& n) { return std::make_shared<Node>(*n); }
NodePtr make_null(const SourceMark& m) {
  auto n = std::make_shared<Node>();
  n->mark = m;
  return n;
}
NodePtr make_map(const SourceMark& m) {
  auto n = make_null(m);
  n->kind = Node::Kind::kMap;
  return n;
}

namespace {
void emit(YAML::Emitter& out, const Node& n) {
  switch (n.kind) {
    case Node::Kind::kNull: out << YAML::Null; break;
    case Node::Kind::kScalar:
      if (n.plain) out << n.value;
      else out << YAML::DoubleQuoted << n.value;
      break;
    case Node::Kind::kSequence: {
      bool flow = !n.items.empty();
      for (const auto& c : n.items) if (!c->is_scalar() && !(c->is_seq() && c->expanded <= 8)) flow = false;
      if (flow) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& c : n.items) emit(out, *c);
      out << YAML::EndSeq;
      break;
    }
    case Node::Kind::kMap:
      out << YAML::BeginMap;
      for (const auto& e : n.entries) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, *e.value);
      }
      out << YAML::EndMap;
      break;
  }
}

// JSON written directly (nlohmann's ordered_json inserts in linear time per key);
// nlohmann formats the scalars.
void write_json(std::string& out, const Node& n, int indent, int depth) {
  auto newline = [&](int d) {
    if (indent < 0) return;
    out += '\n';
    out.append(static_cast<std::size_t>(indent * d), ' ');
  };
  switch (n.kind) {
    case Node::Kind::kNull: out += "null"; return;
    case Node::Kind::kScalar: {
      const Scalar s = resolve(n);
      switch (s.type) {
        case ScalarType::kNull: out += "null"; return;
        case ScalarType::kBool: out += s.b ? "true" : "false"; return;
        case ScalarType::kInt: out += std::to_string(s.i); return;
        case ScalarType::kDouble:
          if (std::isfinite(s.d)) { out += nlohmann::json(s.d).dump(); return; }
          break;
        case ScalarType::kString: break;
      }
      out += nlohmann::json(n.value).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      return;
    }
    case Node::Kind::kSequence: {
      if (n.items.empty()) { out += "[]"; return; }
      out += '[';
      for (std::size_t i = 0; i < n.items.size(); ++i) {
        if (i) out += ',';
        newline(depth + 1);
        write_json(out, *n.items[i], indent, depth + 1);
      }
      newline(depth);
      out += ']';
      return;
    }
    case Node::Kind::kMap: {
      if (n.entries.empty()) { out += "{}"; return; }
      out += '{';
      for (std::size_t i = 0; i < n.entries.size(); ++i) {
        if (i) out += ',';
        newline(depth + 1);
        out += nlohmann::json(n.entries[i].key).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
        out += indent < 0 ? ":" : ": ";
        write_json(out, *n.entries[i].value, indent, depth + 1);
      }
      newline(depth);
      out += '}';
      return;
    }
  }
}
}  // namespace

std::string emit_yaml(const Node& n) {
  YAML::Emitter out;
  out.SetIndent(2);
  emit(out, n);
  std::string s(out.c_str(), out.size());  // (c_str() alone would stop at a NUL)
  if (!s.empty() && s.back() != '\n') s += '\n';
  return s;
}

std::string emit_json(const Node& n, int indent) {
  std::string out;
  write_json(out, n, indent, 0);
  return out;
}

}  // namespace yaml
}  // namespace mppi
