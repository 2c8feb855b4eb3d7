// Config reading: typed getters, --set overrides by dotted path, unknown keys rejected.
#include "common/config.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace wheelslam::common {
namespace {

TEST(ConfigTest, ReadsValuesAndDefaults) {
  Config c = Config::FromString("a:\n  b: 2.5\n  n: 3\n  flag: true\n  s: hi\n", "t.yaml");
  EXPECT_DOUBLE_EQ(c.GetDouble("a.b", 0.0), 2.5);
  EXPECT_EQ(c.GetInt("a.n", 0), 3);
  EXPECT_TRUE(c.GetBool("a.flag", false));
  EXPECT_EQ(c.GetString("a.s", ""), "hi");
  EXPECT_DOUBLE_EQ(c.GetDouble("a.missing", 7.0), 7.0);
  EXPECT_NO_THROW(c.CheckAllKeysUsed());
}

TEST(ConfigTest, UnknownKeyIsNamed) {
  Config c = Config::FromString("a:\n  b: 1\n  typo: 2\n", "t.yaml");
  c.GetInt("a.b", 0);
  try {
    c.CheckAllKeysUsed();
    FAIL() << "unknown key accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("a.typo"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t.yaml"), std::string::npos) << e.what();
  }
}

TEST(ConfigTest, OverrideByDottedPathLastWins) {
  Config c = Config::FromString("a:\n  b: 1\n", "t.yaml");
  c.Override("a.b=2");
  c.Override("a.b=3");
  c.Override("x.y.z=4.5");
  EXPECT_EQ(c.GetInt("a.b", 0), 3);
  EXPECT_DOUBLE_EQ(c.GetDouble("x.y.z", 0), 4.5);
  EXPECT_THROW(c.Override("novalue"), ConfigError);
  EXPECT_THROW(c.Override("a.b.c=1"), ConfigError);  // a.b is a value
}

TEST(ConfigTest, WrongTypesAndMalformedYaml) {
  Config c = Config::FromString("n: abc\nd: 1.5x\nb: maybe\n", "t.yaml");
  EXPECT_THROW(c.GetInt("n", 0), ConfigError);
  EXPECT_THROW(c.GetDouble("d", 0), ConfigError);
  EXPECT_THROW(c.GetBool("b", false), ConfigError);
  EXPECT_THROW(Config::FromString("a: [1, 2\n", "bad.yaml"), ConfigError);
  EXPECT_THROW(Config::FromFile("/nonexistent/config.yaml"), ConfigError);
}

TEST(ConfigTest, EffectiveConfigRoundTrips) {
  Config c = Config::FromString("a:\n  b: 0.1\n", "t.yaml");
  c.GetDouble("a.b", 0.0);
  c.GetInt("a.n", 5);
  Config again = Config::FromString(c.EffectiveYaml(), "effective");
  EXPECT_DOUBLE_EQ(again.GetDouble("a.b", 0.0), 0.1);
  EXPECT_EQ(again.GetInt("a.n", 0), 5);
}

}  // namespace
}  // namespace wheelslam::common
