// The strict YAML reader behind configs, --set values and scenarios (issue 9): hostile documents
// are rejected with the source and line, never crash, never expand.
#include <string>

#include <gtest/gtest.h>

#include "common/config.h"
#include "common/error.h"
#include "common/yaml_reader.h"

namespace wheelslam::common {
namespace {

// The ConfigError message of reading `text`, or "" when it was accepted.
std::string Rejection(const std::string& text) {
  try {
    ReadYaml(text, "t.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

void ExpectRejected(const std::string& text, const std::string& fragment) {
  const std::string message = Rejection(text);
  EXPECT_NE(message.find(fragment), std::string::npos) << text << "\n-> '" << message << "'";
  EXPECT_EQ(message.rfind("t.yaml", 0), 0u) << message;
}

TEST(YamlReaderTest, ReadsTheSubsetConfigsUse) {
  const YAML::Node n = ReadYaml("a:\n  b: 2.5\n  s: \"x y\"\n  l: [[0, 1], [2, 3]]\n  e: ~\n", "t");
  EXPECT_EQ(n["a"]["b"].Scalar(), "2.5");
  EXPECT_EQ(n["a"]["s"].Scalar(), "x y");
  EXPECT_EQ(n["a"]["l"][1][0].Scalar(), "2");
  EXPECT_TRUE(n["a"]["e"].IsNull());
  EXPECT_TRUE(ReadYaml("", "t").IsNull());
  EXPECT_TRUE(ReadYaml("# only a comment\n", "t").IsNull());
  EXPECT_EQ(ReadYaml("a: 1\n...\n", "t")["a"].Scalar(), "1");  // an explicit document end is fine
}

TEST(YamlReaderTest, AliasesAndAnchorsAreRejectedNotExpanded) {
  ExpectRejected("a: &a\n  b: *a\n", "line 1: anchors (&a)");  // self-reference: was a stack overflow
  ExpectRejected("x: &x 1\ny: *x\n", "line 1: anchors");
  ExpectRejected("{y: *x}", "anchor");  // an alias of nothing
  // "Billion laughs": 26 levels of 9 aliases each used to take minutes and gigabytes.
  std::string laughs = "l0: &l0 [lol]\n";
  for (int i = 1; i < 26; ++i) {
    laughs += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [";
    for (int k = 0; k < 9; ++k) laughs += (k ? ", *l" : "*l") + std::to_string(i - 1);
    laughs += "]\n";
  }
  ExpectRejected(laughs, "line 1: anchors (&l0)");
}

TEST(YamlReaderTest, OneDocumentOnly) {
  ExpectRejected("a: 1\n---\nfrontend: {particles: -5, bogus: 1}\n", "line 2: a second YAML document");
  ExpectRejected("a: 1\n---\n", "second YAML document");
}

TEST(YamlReaderTest, KeysArePlainUniqueNames) {
  ExpectRejected("a: 1\nb: 2\na: 3\n", "line 3: duplicate key 'a' (first at line 1)");
  ExpectRejected("frontend:\n  particles: 5\n  particles: 7\n", "line 3: duplicate key 'particles'");
  ExpectRejected("\"\": 1\n", "line 1: empty key");
  ExpectRejected("~: 1\n", "empty key");
  ExpectRejected("\"frontend.particles\": 7\n", "line 1: key 'frontend.particles' contains a '.'");
  ExpectRejected("frontend: {\"map.cell_size_m\": -5}\n", "key 'map.cell_size_m' contains a '.'");
  ExpectRejected("a: 1\n? [1, 2]\n: 3\n", "line 2: complex key (a list");
  ExpectRejected("? {x: 1}\n: 3\n", "complex key (a mapping");
  // The same keys in different mappings are fine.
  EXPECT_EQ(Rejection("a: {x: 1}\nb: {x: 2}\n"), "");
}

TEST(YamlReaderTest, DepthNodeCountAndSizeAreBounded) {
  ExpectRejected(std::string(100000, '[') + std::string(100000, ']'), "nested deeper than 64");
  YamlLimits small;
  small.max_nodes = 10;
  EXPECT_THROW(ReadYaml("[1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]", "t", small), ConfigError);
  small.max_bytes = 4;
  EXPECT_THROW(ReadYaml("a: 12", "t", small), ConfigError);
}

TEST(YamlReaderTest, MalformedTextNamesTheLine) {
  ExpectRejected("a:\n  b: [1, 2\n", "malformed YAML");
  ExpectRejected("a: 1\n b: 2\n  - c\n", "line");
}

TEST(YamlReaderTest, ConfigAndSetUseTheSameRules) {
  EXPECT_THROW(Config::FromString("a: &a\n  b: *a\n", "c.yaml"), ConfigError);
  EXPECT_THROW(Config::FromString("\"frontend.particles\": 7\n", "c.yaml"), ConfigError);
  Config c = Config::FromString("a:\n  b: 1\n", "c.yaml");
  EXPECT_THROW(c.Override("extra=&x {y: *x}"), ConfigError);
  EXPECT_THROW(c.Override("a={x: 1, x: 2}"), ConfigError);
  EXPECT_THROW(c.Override("a={\"b.c\": 1}"), ConfigError);
  EXPECT_THROW(c.Override("a..b=1"), ConfigError);
  EXPECT_THROW(c.Override("a.=1"), ConfigError);
  EXPECT_THROW(c.Override(".a=1"), ConfigError);
  EXPECT_THROW(c.Override("a=1\n---\n2"), ConfigError);
  try {
    c.Override("extra=&x {y: *x}");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set extra"), std::string::npos) << e.what();
  }
  c.Override("a.b=3");
  EXPECT_EQ(c.GetInt("a.b", 0), 3);
}

}  // namespace
}  // namespace wheelslam::common
