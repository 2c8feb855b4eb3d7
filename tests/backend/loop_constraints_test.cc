// From closure to constraint: the roll correlation, the lag refinement and the constraint pairs.
#include "backend/loop_constraints.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/random.h"

namespace wheelslam::backend {
namespace {

std::vector<common::DrRow> WhiteRoll(int n, uint64_t seed) {
  common::Rng rng(seed);
  std::vector<common::DrRow> rows(n);
  for (int i = 0; i < n; ++i) {
    rows[i].time = 0.1 * i;
    rows[i].distance = i == 0 ? 0.0 : 0.5;
    rows[i].roll = 0.01 * rng.Normal();
  }
  return rows;
}

TEST(RollCorrelationTest, HandCases) {
  std::vector<common::DrRow> rows = WhiteRoll(400, 1);
  EXPECT_NEAR(RollCorrelation(rows, 150, 150, 100), 1.0, 1e-12);
  for (int j = 0; j < 100; ++j) rows[300 - j].roll = -rows[150 - j].roll;
  EXPECT_NEAR(RollCorrelation(rows, 300, 150, 100), -1.0, 1e-12);
  EXPECT_TRUE(std::isnan(RollCorrelation(rows, 300, 50, 100)));  // reaches before row 0
  for (int j = 0; j < 100; ++j) rows[399 - j].roll = 0.02;
  EXPECT_TRUE(std::isnan(RollCorrelation(rows, 399, 150, 100)));  // zero variance
}

TEST(RefineClosureTest, FindsTheLagOfARepeatedProfile) {
  std::vector<common::DrRow> rows = WhiteRoll(1200, 2);
  // Rows 800 - 99 .. 800 repeat rows 303 - 99 .. 303: the true match of row 800 is row 303.
  for (int j = 0; j < 150; ++j) rows[800 - j].roll = rows[303 - j].roll + 0.001 * (j % 3);
  ConstraintModelOptions options;
  options.max_lag_rows = 10;
  const common::LoopClosure closure{800, 300, 0.5, 3};
  const RefinedClosure refined = RefineClosure(closure, rows, options);
  EXPECT_EQ(refined.matched_row, 303);
  EXPECT_GT(refined.correlation, 0.99);
  EXPECT_LE(std::abs(refined.fraction), 0.5);
  // A lag beyond the search window is not found.
  options.max_lag_rows = 2;
  EXPECT_NE(RefineClosure(closure, rows, options).matched_row, 303);
  // Refinement off: the closure as it came.
  options.max_lag_rows = 0;
  const RefinedClosure unrefined = RefineClosure(closure, rows, options);
  EXPECT_EQ(unrefined.matched_row, 300);
  EXPECT_EQ(unrefined.fraction, 0.0);
}

TEST(ClosureConstraintsTest, PairsAcrossTheMatchedSequence) {
  const std::vector<common::DrRow> rows = WhiteRoll(1200, 3);
  ConstraintModelOptions options;
  options.pairs = 3;
  options.pair_spacing_rows = 40;
  RefinedClosure refined;
  refined.closure = {900, 300, 0.6, 3};
  refined.matched_row = 302;
  refined.fraction = 0.2;
  const auto constraints = ClosureConstraints(refined, rows, options);
  ASSERT_EQ(constraints.size(), 3u);
  for (int p = 0; p < 3; ++p) {
    const auto& c = constraints[p];
    EXPECT_EQ(c.from, 302 - 40 * p);
    EXPECT_EQ(c.to, 900 - 40 * p);
    EXPECT_TRUE(c.is_loop);
    EXPECT_NEAR(c.measurement.north, 0.2 * 0.5, 1e-12);  // f rows of 0.5 m along-track
    EXPECT_EQ(c.measurement.east, 0.0);
    EXPECT_EQ(c.measurement.heading, 0.0);
    // Each pair carries 1/3 of the information of one closure.
    EXPECT_NEAR(c.information(0, 0), 1.0 / (3 * 0.6 * 0.6), 1e-12);
    EXPECT_NEAR(c.information(1, 1), 1.0 / (3 * 0.75 * 0.75), 1e-12);
    EXPECT_NEAR(c.information(2, 2), 1.0 / (3 * options.heading_std_rad * options.heading_std_rad),
                1e-9);
    EXPECT_EQ(c.information(0, 1), 0.0);
  }
  // Pairs that would reach before row 0 are left out.
  refined.matched_row = 50;
  EXPECT_EQ(ClosureConstraints(refined, rows, options).size(), 2u);
}

}  // namespace
}  // namespace wheelslam::backend
