#include "common/trajectory_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::common {
namespace {

// printf's digits, except that values rounding to zero print without a sign (our files never
// show "-0.000").
std::string Printf(double value, int precision) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "%.*f", precision, value);
  std::string s = buffer;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

TEST(AppendFixedTest, MatchesPrintfAwayFromTies) {
  Rng rng(11);
  int compared = 0;
  for (int trial = 0; trial < 200000; ++trial) {
    const int precision = static_cast<int>(rng.Uniform() * 16);  // 0..15
    const double magnitude = std::pow(10.0, rng.Uniform() * 14.0 - 8.0);
    const double value = (rng.Uniform() < 0.5 ? -1.0 : 1.0) * magnitude * rng.Uniform();
    // Skip values near a rounding tie of the last digit (within the scaled product's own
    // rounding error): there it may decide the other way than printf's exact arithmetic.
    const double scaled = std::abs(value) * std::pow(10.0, precision);
    if (std::abs(scaled - std::floor(scaled) - 0.5) < 1e-9 + 1e-15 * scaled) continue;
    std::string out;
    AppendFixed(&out, value, precision);
    ASSERT_EQ(out, Printf(value, precision)) << value << " precision " << precision;
    ++compared;
  }
  EXPECT_GT(compared, 150000);
}

TEST(AppendFixedTest, EdgeCases) {
  const struct {
    double value;
    int precision;
    const char* expected;
  } cases[] = {{0.0, 3, "0.000"},       {0.0, 0, "0"},          {-0.0, 2, "0.00"},
               {-0.0004, 3, "0.000"},   {-0.0006, 3, "-0.001"}, {9.5, 0, "10"},
               {10.0, 0, "10"},         {100.0, 1, "100.0"},    {99.999, 2, "100.00"},
               {1e15, 0, "1000000000000000"}, {123456.789, 6, "123456.789000"},
               {-7.25, 1, "-7.3"},      {1e20, 2, "100000000000000000000.00"}};
  for (const auto& c : cases) {
    std::string out;
    AppendFixed(&out, c.value, c.precision);
    EXPECT_EQ(out, c.expected) << c.value << " precision " << c.precision;
  }
}

TEST(TextWriterTest, SameTextAsAppendAcrossManyFlushes) {
  Rng rng(3);
  std::ostringstream stream;
  std::string expected;
  {
    TextWriter writer(stream);
    for (int i = 0; i < 30000; ++i) {  // ~600 KB: the 64 KiB buffer goes out several times
      const double v = (rng.Uniform() - 0.5) * 1e6;
      const int precision = i % 13;
      writer.Fixed(v, precision);
      AppendFixed(&expected, v, precision);
      writer.Char(',');
      expected += ',';
      writer.Int(i - 15000);
      expected += std::to_string(i - 15000);
      writer.Text(" | ");
      expected += " | ";
    }
    writer.Text(std::string(70000, 'x'));  // longer than the buffer
    expected += std::string(70000, 'x');
    writer.Fixed(1e300, 3);  // beyond the fast path
    AppendFixed(&expected, 1e300, 3);
  }
  EXPECT_EQ(stream.str(), expected);
}

TEST(TumTest, OneLinePerPoseWithUnitQuaternion) {
  Trajectory t;
  for (int i = 0; i < 5; ++i) {
    t.times.push_back(100.0 + i);
    t.poses.push_back({1.5 * i, -2.0 * i, 0.3 * i - 0.6});
  }
  std::ostringstream stream;
  WriteTum(stream, t);
  const std::string text = stream.str();
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line[0], '#');
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream fields(line);
    double time, x, y, z, qx, qy, qz, qw;
    ASSERT_TRUE(fields >> time >> x >> y >> z >> qx >> qy >> qz >> qw) << line;
    EXPECT_DOUBLE_EQ(time, 100.0 + i);
    EXPECT_NEAR(x, -2.0 * i, 1e-9);  // ENU: x = east
    EXPECT_NEAR(y, 1.5 * i, 1e-9);   // y = north
    EXPECT_NEAR(2.0 * std::atan2(qz, qw), 0.5 * kPi - (0.3 * i - 0.6), 1e-11);
    EXPECT_NEAR(qz * qz + qw * qw, 1.0, 1e-11);
    EXPECT_GE(qw, 0.0);
  }
  EXPECT_FALSE(std::getline(in, line));
}

// Hand-computed ENU poses: heading north (0) is yaw +90 deg, east (pi/2) is yaw 0, south is
// yaw -90 deg, west (-pi/2) is yaw 180 deg; a step north moves y, a step east moves x.
TEST(TumTest, EnuConventionByHand) {
  EXPECT_NEAR(TumYawFromHeading(0.0), 0.5 * kPi, 1e-15);
  EXPECT_NEAR(TumYawFromHeading(0.5 * kPi), 0.0, 1e-15);
  EXPECT_NEAR(TumYawFromHeading(kPi), -0.5 * kPi, 1e-15);
  EXPECT_NEAR(std::abs(TumYawFromHeading(-0.5 * kPi)), kPi, 1e-15);
  for (double h : {-3.0, -1.0, 0.2, 2.5}) EXPECT_NEAR(TumYawFromHeading(TumYawFromHeading(h)), h, 1e-15);
  Trajectory t{{0.0}, {{3.0, 4.0, 0.5 * kPi}}};  // 3 m north, 4 m east, heading east
  std::ostringstream stream;
  WriteTum(stream, t);
  const std::string text = stream.str();
  EXPECT_NE(text.find("\n0.000000 4.000000000 3.000000000 0 0 0 0.000000000000 1.000000000000\n"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace wheelslam::common
