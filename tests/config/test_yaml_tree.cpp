// The marked YAML tree under the loader: marks, quoting, anchors, merges,
// duplicates in any position, expansion bombs, scalar resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "yaml_tree.hpp"

namespace {

using mppi::yaml::Node;
using mppi::yaml::ScalarType;

std::string parse_error(const std::string& text) {
  try {
    mppi::yaml::parse(text, "t.yaml");
  } catch (const mppi::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(YamlTree, MarksAreOneBased) {
  const auto root = mppi::yaml::parse("a: 1\nb:\n  c: [x, 'y']\n", "t.yaml");
  ASSERT_TRUE(root->is_map());
  EXPECT_EQ(root->mark.line, 1);
  EXPECT_EQ(root->mark.column, 1);
  const auto* b = root->find("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->key_mark.line, 2);
  EXPECT_EQ(b->key_mark.column, 1);
  const auto* c = b->value->find("c");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->key_mark.line, 3);
  EXPECT_EQ(c->key_mark.column, 3);
  ASSERT_EQ(c->value->items.size(), 2u);
  EXPECT_EQ(c->value->items[1]->mark.column, 10);
  EXPECT_TRUE(c->value->items[0]->plain);
  EXPECT_FALSE(c->value->items[1]->plain);
  EXPECT_EQ(c->value->items[0]->mark.file, "t.yaml");
}

TEST(YamlTree, EmptyValueIsNullAtItsKey) {
  const auto root = mppi::yaml::parse("a:\nb: 2\n", "t.yaml");
  const auto* a = root->find("a");
  ASSERT_NE(a, nullptr);
  EXPECT_TRUE(a->value->is_null());
  EXPECT_EQ(a->value->mark.line, 1);
}

TEST(YamlTree, EmptyDocumentIsNull) {
  const auto root = mppi::yaml::parse("# only a comment\n", "t.yaml");
  EXPECT_TRUE(root->is_null());
  EXPECT_EQ(root->mark.line, 1);
}

TEST(YamlTree, DuplicatesAnywhere) {
  EXPECT_EQ(parse_error("a: {x: 1, y: 2, x: 3}\n"),
            "t.yaml:1:17: a.x: duplicate key 'x' (first defined at line 1); remove one of them");
  EXPECT_EQ(parse_error("l:\n  - k: 1\n    k: 2\n"),
            "t.yaml:3:5: l[0].k: duplicate key 'k' (first defined at line 2); remove one of them");
  EXPECT_EQ(parse_error("a: 1\nb: 2\na: 3\n"),
            "t.yaml:3:1: a: duplicate key 'a' (first defined at line 1); remove one of them");
}

TEST(YamlTree, ComplexKeysRejected) {
  EXPECT_EQ(parse_error("? [1, 2]\n: 3\n"),
            "t.yaml:1:3: a list used as a mapping key; keys must be plain names");
  EXPECT_EQ(parse_error("{a: 1}: 2\n"), "t.yaml:1:1: a mapping used as a mapping key; keys must be plain names");
}

TEST(YamlTree, AnchorsAliasesAndMerges) {
  const auto root = mppi::yaml::parse(
      "base: &b {x: 1, y: 2}\nuse: *b\nmerged:\n  <<: *b\n  y: 5\n  z: 6\n", "t.yaml");
  const auto* use = root->find("use");
  ASSERT_NE(use, nullptr);
  EXPECT_EQ(use->value, root->find("base")->value);  // shared, not copied
  const auto& m = *root->find("merged")->value;
  ASSERT_EQ(m.entries.size(), 3u);
  EXPECT_EQ(m.find("x")->value->value, "1");
  EXPECT_TRUE(m.find("x")->merged);
  EXPECT_EQ(m.find("y")->value->value, "5");  // explicit keys win
  EXPECT_FALSE(m.find("y")->merged);
  EXPECT_EQ(m.find("z")->value->value, "6");
  EXPECT_EQ(parse_error("a:\n  <<: 3\n"), "t.yaml:2:3: a: '<<' must be followed by a mapping or a list of mappings");
}

TEST(YamlTree, AliasBombIsBounded) {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i) {
    text += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int j = 0; j < 10; ++j) text += std::string(j ? ", " : "") + "*a" + std::to_string(i - 1);
    text += "]\n";
  }
  const std::string e = parse_error(text);
  EXPECT_NE(e.find("expands to more than a million nodes"), std::string::npos) << e;
}

TEST(YamlTree, UnterminatedQuotes) {
  EXPECT_EQ(parse_error("a: 'abc\nb: 1\n"),
            "t.yaml:1:4: a: unterminated quoted string (no closing ' before the end of the file); add the closing "
            "quote");
  // Closed much later: the string ran over a line that looks like a key.
  EXPECT_EQ(parse_error("a: \"abc\nb: 1\nc: \"d\"\n"),
            "t.yaml:1:4: a: quoted string runs on over line 2 which looks like a key; is a closing \" missing?");
  // A legitimate multi-line quoted string is fine, escapes included.
  const auto root = mppi::yaml::parse("a: \"one \\\" two\n  three\"\nb: 'it''s'\n", "t.yaml");
  EXPECT_EQ(root->find("a")->value->value, "one \" two three");
  EXPECT_EQ(root->find("b")->value->value, "it's");
}

TEST(YamlTree, TabIndentationIsNamed) {
  EXPECT_EQ(parse_error("a:\n\tb: 1\n"),
            "t.yaml:2:3: YAML syntax error: illegal map value; indent with spaces, not tabs");
}

TEST(YamlTree, CrlfLineEndings) {
  const auto root = mppi::yaml::parse("a: 1\r\nb:\r\n  c: 'x'\r\n", "t.yaml");
  EXPECT_EQ(root->find("b")->value->find("c")->key_mark.line, 3);
  EXPECT_EQ(root->find("b")->value->find("c")->value->value, "x");
}

TEST(YamlTree, ScalarResolution) {
  auto scalar = [](const std::string& text) {
    auto root = mppi::yaml::parse("v: " + text + "\n", "t.yaml");
    return mppi::yaml::resolve(*root->find("v")->value);
  };
  EXPECT_EQ(scalar("12").type, ScalarType::kInt);
  EXPECT_EQ(scalar("-12").i, -12);
  EXPECT_EQ(scalar("0x1F").i, 31);
  EXPECT_EQ(scalar("0o17").i, 15);
  EXPECT_EQ(scalar("-9223372036854775808").i, INT64_MIN);
  EXPECT_EQ(scalar("9223372036854775808").type, ScalarType::kDouble);
  EXPECT_TRUE(scalar("9223372036854775808").int_overflow);
  EXPECT_EQ(scalar("1.5").type, ScalarType::kDouble);
  EXPECT_DOUBLE_EQ(scalar("5e-3").d, 5e-3);
  EXPECT_DOUBLE_EQ(scalar("+.5").d, 0.5);
  EXPECT_DOUBLE_EQ(scalar("1.").d, 1.0);
  EXPECT_TRUE(std::isinf(scalar("-.inf").d));
  EXPECT_TRUE(std::isnan(scalar(".nan").d));
  EXPECT_EQ(scalar("true").type, ScalarType::kBool);
  EXPECT_FALSE(scalar("off").b);
  EXPECT_EQ(scalar("~").type, ScalarType::kNull);
  EXPECT_EQ(scalar("\"12\"").type, ScalarType::kString);
  EXPECT_EQ(scalar("'true'").type, ScalarType::kString);
  EXPECT_EQ(scalar("!!str 12").type, ScalarType::kString);
  EXPECT_EQ(scalar("1e").type, ScalarType::kString);
  EXPECT_EQ(scalar("inf").type, ScalarType::kString);
  EXPECT_EQ(scalar("0x").type, ScalarType::kString);
  EXPECT_EQ(scalar("1_000").type, ScalarType::kString);
}

TEST(YamlTree, EmittersKeepTypes) {
  const auto root = mppi::yaml::parse("a: \"5\"\nb: 5\nc: [1, 'x']\nd: ~\ne: .inf\n", "t.yaml");
  const std::string y = mppi::yaml::emit_yaml(*root);
  const auto again = mppi::yaml::parse(y, "t.yaml");
  EXPECT_FALSE(again->find("a")->value->plain);
  EXPECT_TRUE(again->find("b")->value->plain);
  EXPECT_TRUE(again->find("d")->value->is_null());
  EXPECT_EQ(mppi::yaml::emit_json(*root, -1), R"({"a":"5","b":5,"c":[1,"x"],"d":null,"e":".inf"})");
}

}  // namespace
