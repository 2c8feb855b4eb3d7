// Seeded property tests of SE(2) compose / inverse / between and of angle wrapping.
#include "common/pose2.h"

#include <gtest/gtest.h>

#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::common {
namespace {

Pose2 RandomPose(Rng& rng) {
  return {100.0 * (rng.Uniform() - 0.5), 100.0 * (rng.Uniform() - 0.5),
          (2.0 * rng.Uniform() - 1.0) * kPi};
}

TEST(AnglesTest, WrapAngleLandsInRangeAndKeepsDirection) {
  Rng rng(7);
  for (int i = 0; i < 1000; ++i) {
    const double a = (rng.Uniform() - 0.5) * 40.0;
    const double w = WrapAngle(a);
    EXPECT_GE(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-12);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-12);
  }
  EXPECT_DOUBLE_EQ(WrapOnce(kPi + 0.1), -kPi + 0.1);
  EXPECT_DOUBLE_EQ(WrapOnce(-kPi - 0.1), kPi - 0.1);
  EXPECT_DOUBLE_EQ(WrapOnce(0.3), 0.3);
}

TEST(Pose2Test, InverseComposesToIdentity) {
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    const Pose2 a = RandomPose(rng);
    const Pose2 id = Compose(a, Inverse(a));
    EXPECT_NEAR(id.north, 0.0, 1e-12);
    EXPECT_NEAR(id.east, 0.0, 1e-12);
    EXPECT_NEAR(id.heading, 0.0, 1e-12);
  }
}

TEST(Pose2Test, BetweenUndoesCompose) {
  Rng rng(13);
  for (int i = 0; i < 200; ++i) {
    const Pose2 a = RandomPose(rng), b = RandomPose(rng);
    const Pose2 ab = Between(a, b);
    const Pose2 b2 = Compose(a, ab);
    EXPECT_NEAR(b2.north, b.north, 1e-9);
    EXPECT_NEAR(b2.east, b.east, 1e-9);
    EXPECT_NEAR(std::remainder(b2.heading - b.heading, kTwoPi), 0.0, 1e-12);
  }
}

TEST(Pose2Test, HandComputedCompose) {
  // Heading 90 deg (facing east): one metre forward is one metre east.
  const Pose2 p = Compose({1.0, 2.0, kPi / 2}, {1.0, 0.0, 0.0});
  EXPECT_NEAR(p.north, 1.0, 1e-15);
  EXPECT_NEAR(p.east, 3.0, 1e-15);
}

}  // namespace
}  // namespace wheelslam::common
