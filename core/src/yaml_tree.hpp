// yaml_tree.hpp - a YAML document tree with source marks (internal to mppi_core).
//
// yaml-cpp 0.7's Node drops what the configuration loader needs: it accepts
// duplicate keys silently, keeps no mark for missing keys and does not tell a
// quoted "5" from a plain 5 once loaded. This tree is built from yaml-cpp's
// parser events instead: every node keeps its 1-based mark, duplicates are
// rejected with both positions, quoted scalars stay strings, anchors/aliases
// are shared (with a bound on the expanded size), `<<` merge keys are applied,
// and an unterminated quote that swallowed the rest of the file is reported.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mppi/config.hpp"

namespace mppi {
namespace yaml {

struct Node;
using NodePtr = std::shared_ptr<Node>;

struct Entry {
  std::string key;
  SourceMark key_mark;
  NodePtr value;
  bool merged = false;  ///< came from a `<<` merge key
};

struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMap };
  Kind kind = Kind::kNull;
  SourceMark mark;
  std::string value;           ///< scalar text
  bool plain = true;           ///< plain scalar (type resolved); false: quoted, block or !!str
  std::vector<NodePtr> items;  ///< sequence
  std::vector<Entry> entries;  ///< mapping, in document order
  std::uint64_t expanded = 1;  ///< node count with aliases expanded

  bool is_null() const { return kind == Kind::kNull; }
  bool is_scalar() const { return kind == Kind::kScalar; }
  bool is_seq() const { return kind == Kind::kSequence; }
  bool is_map() const { return kind == Kind::kMap; }
  const Entry* find(const std::string& key) const;
  Entry* find(const std::string& key);
};

/// Type of a scalar after YAML core-schema resolution (plain scalars only;
/// quoted ones are always strings).
enum class ScalarType { kNull, kBool, kInt, kDouble, kString };
struct Scalar {
  ScalarType type = ScalarType::kNull;
  bool b = false;
  std::int64_t i = 0;
  double d = 0.0;
  bool int_overflow = false;  ///< looked like an integer but does not fit 64 bits
};
Scalar resolve(const Node& n);

/// "null", "bool true", "int 3", "double 2.5", "string 'abc'", "list", "mapping".
std::string describe(const Node& n);

/// Parses one document. Empty input gives a null node with mark 1:1.
/// Throws ConfigError (file:line:col) on syntax errors, duplicate keys,
/// complex keys, several documents, unterminated quotes, expansion bombs.
NodePtr parse(const std::string& text, const std::string& filename);

/// Well-formed UTF-8 (no overlong forms, no surrogates).
bool valid_utf8(const std::string& s);

/// Shallow copy (children shared): used for copy-on-write edits.
NodePtr clone(const NodePtr& n);
NodePtr make_null(const SourceMark& m);
NodePtr make_map(const SourceMark& m);

/// Block-style YAML text (quoted scalars stay quoted).
std::string emit_yaml(const Node& n);
/// JSON text (plain scalars typed, key order kept; non-finite doubles as strings).
std::string emit_json(const Node& n, int indent = 2);

}  // namespace yaml

/// A plugin instance's parameter namespace: the subtree under `params:`.
class ParamsNode {
 public:
  yaml::NodePtr node;  ///< a mapping (or null)
  SourceMark mark;     ///< of the `params:` key
};

}  // namespace mppi
