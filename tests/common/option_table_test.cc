// common/option_table.h: ranges as written, each kind of row read, checked, converted and
// recorded, the messages, and the README table.
#include "common/option_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "common/error.h"
#include "tests/common/option_table_probe.h"

namespace wheelslam::common {
namespace {

TEST(RangeTest, ParsesTheDocsNotation) {
  const Range half_open("[0, 1)");
  EXPECT_TRUE(half_open.Contains(0.0));
  EXPECT_FALSE(half_open.Contains(1.0));
  EXPECT_FALSE(half_open.Contains(std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(half_open.MustBe(), "must be in [0, 1)");
  const Range positive("> 0", "", " or auto");
  EXPECT_FALSE(positive.Contains(0.0));
  EXPECT_TRUE(positive.Contains(1e-300));
  EXPECT_EQ(positive.MustBe(), "must be > 0 or auto");
  const Range at_most("<= 5", "a cap");
  EXPECT_TRUE(at_most.Contains(5.0));
  EXPECT_FALSE(at_most.Contains(5.5));
  EXPECT_EQ(at_most.MustBe(), "must be <= 5 (a cap)");
  EXPECT_EQ(at_most.Described(), "<= 5 (a cap)");
  EXPECT_EQ(Range("(0, 1e6]").Interval(Text10), "(0, 1000000]");
  EXPECT_EQ(Range(">= 0", "0: off").Interval(Text10), ">= 0 (0: off)");
  EXPECT_TRUE(Range().Contains(-1e300));
  EXPECT_TRUE(Range::CheckedByHand("[0, window)").Contains(99.0));
  for (const char* bad : {"[0 1]", "(0, x]", "0..8", "=> 1", "[1, 2"}) {
    EXPECT_THROW(Range{bad}, std::logic_error) << bad;
  }
}

enum class Mode { kFast, kSlow };

struct Example {
  double angle = DegToRad(0.05);
  int count = 5;
  uint64_t seed = 1;
  bool on = false;
  std::string name = "x";
  Mode mode = Mode::kSlow;
  double duration = std::numeric_limits<double>::quiet_NaN();  // NaN: auto
  double heading = 0.0;
  bool heading_from_file = false;
  Eigen::Vector3d arm = Eigen::Vector3d(0.5, 0.0, -0.25);
};

const OptionTable<Example>& Table() {
  static const OptionTable<Example> table = [] {
    OptionTable<Example> t(KeyEqualsValueMessage);
    t.Real("t.angle_deg", WHEELSLAM_MEMBER(Example, angle), kDegrees, Range("[0, 180)"),
           "an angle");
    t.Integer("t.count", WHEELSLAM_MEMBER(Example, count), Range("[1, 10]"), "a count", "rows");
    t.Integer<uint64_t>("t.seed", WHEELSLAM_MEMBER(Example, seed), Range(">= 0"), "a seed");
    t.Bool("t.on", WHEELSLAM_MEMBER(Example, on), "a switch");
    t.Text("t.name", WHEELSLAM_MEMBER(Example, name), "a name");
    t.Names<Mode>("t.mode", WHEELSLAM_MEMBER(Example, mode),
                  {{"fast", static_cast<int>(Mode::kFast), "no checks"},
                   {"slow", static_cast<int>(Mode::kSlow)}},
                  "the mode");
    t.NumberOrWord("t.duration_s", WHEELSLAM_MEMBER(Example, duration), Plain("s"), "auto", nullptr,
                   Range("> 0", "", " or auto"), "a duration | or auto");
    t.NumberOrWord("t.heading_deg", WHEELSLAM_MEMBER(Example, heading), kDegrees, "file",
                   WHEELSLAM_MEMBER(Example, heading_from_file), Range(), "a heading");
    t.Vector3("t.arm_m", WHEELSLAM_MEMBER(Example, arm), "m", "", "a lever arm");
    return t;
  }();
  return table;
}

std::string Message(const std::string& yaml) {
  Config config = Config::FromString(yaml, "t.yaml");
  Example e;
  return testing::ConfigErrorOf([&] { Table().Read(config, &e); });
}

TEST(OptionTableTest, AbsentKeysKeepTheDefaultsAndRecordThemAsTyped) {
  Config config;
  Example e;
  Table().Read(config, &e);
  const Example d;
  EXPECT_EQ(e.angle, d.angle);  // the bits of the in-class default, not a round trip
  EXPECT_EQ(e.count, 5);
  EXPECT_TRUE(std::isnan(e.duration));
  EXPECT_FALSE(e.heading_from_file);
  EXPECT_EQ(config.EffectiveYaml(),
            "t:\n  angle_deg: 0.05\n  count: 5\n  seed: 1\n  on: false\n  name: x\n  mode: slow\n"
            "  duration_s: auto\n  heading_deg: 0\n  arm_m:\n    - 0.5\n    - 0\n    - -0.25\n");
  // The README's row of each kind.
  const std::string md = Table().Markdown();
  EXPECT_EQ(md.substr(0, md.find('\n')), "| key | unit | range | default | meaning |");
  EXPECT_NE(md.find("| `t.angle_deg` | deg | [0, 180) | 0.05 | an angle |"), std::string::npos);
  EXPECT_NE(md.find("| `t.count` | rows | [1, 10] | 5 | a count |"), std::string::npos);
  EXPECT_NE(md.find("| `t.mode` | | fast, slow | `slow` | the mode |"), std::string::npos);
  EXPECT_NE(md.find("| `t.duration_s` | s | > 0 or `auto` | `auto` | a duration \\| or auto |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `t.arm_m` | m | | [0.5, 0, -0.25] | a lever arm |"), std::string::npos);
}

TEST(OptionTableTest, GivenKeysAreConvertedOnce) {
  Config config = Config::FromString(
      "t: {angle_deg: 30, count: 7, seed: 9, on: true, name: y, mode: fast, duration_s: 2.5,"
      " heading_deg: file, arm_m: [1, 2, 3]}\n",
      "t.yaml");
  Example e;
  Table().Read(config, &e);
  EXPECT_EQ(e.angle, DegToRad(30.0));
  EXPECT_EQ(e.count, 7);
  EXPECT_EQ(e.seed, 9u);
  EXPECT_TRUE(e.on);
  EXPECT_EQ(e.name, "y");
  EXPECT_EQ(e.mode, Mode::kFast);
  EXPECT_EQ(e.duration, 2.5);
  EXPECT_TRUE(e.heading_from_file);
  EXPECT_EQ(e.heading, 0.0);
  EXPECT_EQ(e.arm, Eigen::Vector3d(1, 2, 3));
  EXPECT_NO_THROW(config.CheckAllKeysUsed());
  Config numbers = Config::FromString("t: {duration_s: auto, heading_deg: -90}\n", "t.yaml");
  Table().Read(numbers, &e);
  EXPECT_TRUE(std::isnan(e.duration));
  EXPECT_EQ(e.heading, DegToRad(-90.0));
  EXPECT_FALSE(e.heading_from_file);
}

TEST(OptionTableTest, BadValuesNameTheFileTheKeyAndTheRule) {
  EXPECT_EQ(Message("t: {angle_deg: 180}\n"), "t.yaml: key t.angle_deg = 180: must be in [0, 180)");
  EXPECT_EQ(Message("t: {count: 0}\n"), "t.yaml: key t.count = 0: must be in [1, 10]");
  EXPECT_EQ(Message("t: {seed: -2}\n"), "t.yaml: key t.seed = -2: must be >= 0");
  EXPECT_EQ(Message("t: {count: 2.5}\n"), "t.yaml: key t.count: expected an integer, got '2.5'");
  EXPECT_EQ(Message("t: {mode: medium}\n"),
            "t.yaml: key t.mode: expected 'fast' (no checks) or 'slow', got 'medium'");
  EXPECT_EQ(Message("t: {duration_s: -1}\n"), "t.yaml: key t.duration_s = -1: must be > 0 or auto");
  EXPECT_EQ(Message("t: {duration_s: soon}\n"),
            "t.yaml: key t.duration_s: expected a number or 'auto', got 'soon'");
  EXPECT_EQ(Message("t: {arm_m: [1, 2]}\n"),
            "t.yaml: key t.arm_m: expected 3 numbers, e.g. [0.0, 0.0, 0.02]");
  EXPECT_EQ(Message("t: {arm_m: [1, x, 2]}\n"), "t.yaml: key t.arm_m: element 1 is not a number");
}

TEST(UnitTest, DefaultsReadBackAsWritten) {
  EXPECT_EQ(kDegrees.FromMember(DegToRad(0.05)), 0.05);
  EXPECT_EQ(kDegrees.FromMember(DegToRad(30.0)), 30.0);
  EXPECT_EQ(kAsTyped.FromMember(0.1 + 0.2), 0.1 + 0.2);  // unconverted values are not rounded
  EXPECT_EQ(DefaultText(1e-6), "1e-06");
  EXPECT_EQ(DefaultText(9.80665), "9.80665");
}

}  // namespace
}  // namespace wheelslam::common
