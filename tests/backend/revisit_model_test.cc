// The revisit model (backend/revisit_model.h): grouping, the offset estimate from the roll and
// curvature profiles, its fallback, the rejection of a revisit whose profiles disagree, and
// information that does not grow with the number of closures.
#include "backend/revisit_model.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "backend/constraint_unit.h"
#include "backend/pass_pairs.h"
#include "backend/smoother.h"
#include "backend/smoother_io.h"
#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::backend {
namespace {

// Two passes over the same 400 m road: rows [0, kLap) and [kLap, 2 kLap) drive the same places
// (the second pass's row j is the first pass's row j - kLap), with a smooth roll profile, four
// bends (a closed circuit) or none, and independent sensor noise on each pass.
constexpr int kLap = 800;

std::vector<common::DrRow> TwoPasses(bool with_bend, bool flat_roll, uint32_t seed,
                                     bool scramble_second_roll = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> roll(kLap), dphi(kLap, 0.0);
  const double phase[3] = {0.3, 1.7, 2.9};
  for (int j = 0; j < kLap; ++j) {
    const double s = 0.5 * j;
    roll[j] = flat_roll ? -0.02
                        : -0.02 + 0.008 * std::sin(s / 9.0 + phase[0]) +
                              0.005 * std::sin(s / 4.1 + phase[1]) +
                              0.003 * std::sin(s / 17.0 + phase[2]);
    // A closed circuit: four equal sides, each ending in a 90 deg bend over 20 m.
    if (with_bend && j % 200 >= 80 && j % 200 < 120) dphi[j] = common::DegToRad(90.0) / 40.0;
  }
  std::vector<common::DrRow> rows(2 * kLap);
  for (int j = 0; j < 2 * kLap; ++j) {
    const int k = j % kLap;
    rows[j].time = 0.1 * j;
    rows[j].distance = j == 0 ? 0.0 : 0.5;
    double r = roll[k];
    if (scramble_second_roll && j >= kLap) r = roll[(k * 37 + 11) % kLap];
    rows[j].roll = r + 0.0004 * noise(rng);
    rows[j].heading_increment = j == 0 ? 0.0 : dphi[k] + common::DegToRad(0.005) * noise(rng);
  }
  return rows;
}

// Closures of the second pass at rows [first, last] every `every` rows, each matched to the row
// `misplacement` rows off the truth (the particle's own along-track error).
std::vector<common::LoopClosure> Closures(int first, int last, int every, int misplacement) {
  std::vector<common::LoopClosure> out;
  for (int i = first; i <= last; i += every) out.push_back({i, i - kLap + misplacement, 0.9, 3});
  return out;
}

RevisitSpan All(const std::vector<common::LoopClosure>& closures) {
  RevisitSpan span;
  for (int j = 0; j < static_cast<int>(closures.size()); ++j) span.members.push_back(j);
  return span;
}

TEST(RevisitModelTest, GroupsInterleavedPassesSeparately) {
  // A pass matching two older passes at once (offsets 800 and 1600), closures interleaved, then
  // a gap that closes both.
  std::vector<common::LoopClosure> closures;
  for (int i = 2000; i < 2100; i += 4) {
    closures.push_back({i, i - 800, 0.9, 3});
    closures.push_back({i + 1, i + 1 - 1600 + (i % 8 == 0 ? 2 : 0), 0.9, 3});
  }
  closures.push_back({2300, 1500, 0.9, 3});
  const std::vector<RevisitSpan> spans = GroupRevisits(closures, RevisitModelOptions());
  ASSERT_EQ(spans.size(), 3u);
  EXPECT_EQ(spans[0].size(), 25);
  EXPECT_EQ(spans[1].size(), 25);
  EXPECT_EQ(spans[2].size(), 1);
  for (int j : spans[0].members) EXPECT_EQ(closures[j].row - closures[j].matched_row, 800);
}

TEST(RevisitModelTest, LocatesTheOffsetFromTheProfiles) {
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 1);
  // The search spans +-2 % of the 800 rows between the passes (16 rows).
  for (int misplacement : {-9, 0, 6, 14}) {
    const auto closures = Closures(kLap + 430, kLap + 520, 1, misplacement);
    const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, RevisitModelOptions());
    ASSERT_TRUE(e.located) << misplacement;
    EXPECT_FALSE(e.inconsistent) << e.reason;
    EXPECT_NEAR(e.offset_rows, kLap, 0.3) << misplacement;  // the truth, not the particle's
    EXPECT_NEAR(e.initial_offset_rows, kLap - misplacement, 1e-9);
    EXPECT_LT(e.offset_std_m, 0.5);
    EXPECT_GT(e.roll_correlation, 0.95);
    // Each constraint: row s in the frame of the old pass at s - D, about the identity.
    for (const RevisitConstraint& c : e.constraints) {
      EXPECT_NEAR(c.matched_position, c.constraint.to - e.offset_rows, 1e-9);
      EXPECT_LT(c.constraint.from, c.constraint.to);
      EXPECT_LT(std::hypot(c.constraint.measurement.north, c.constraint.measurement.east), 0.5);
    }
  }
}

TEST(RevisitModelTest, AgainstAPriorMapTheConstraintsStayInTheDriveTheyMatched) {
  // The first pass as two map drives, [0, 700) and [700, kLap), the second pass the drive: a
  // revisit that matched the first map drive and runs on past its end keeps its constraints
  // within it (the second map drive's rows are another place).
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 4);
  const auto closures = Closures(kLap + 600, kLap + 790, 1, 0);
  const RevisitEstimate plain = EstimateRevisit(closures, All(closures), rows, RevisitModelOptions());
  int beyond = 0;
  for (const RevisitConstraint& c : plain.constraints) beyond += c.constraint.from + 1 >= 700;
  ASSERT_GT(beyond, 0) << "the test needs constraints past the first map drive's end";
  RevisitModelOptions in_map;
  in_map.prior_map_starts = {0, 700, kLap};
  const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, in_map);
  ASSERT_FALSE(e.constraints.empty());
  for (const RevisitConstraint& c : e.constraints) {
    EXPECT_GE(c.constraint.from, 0);
    EXPECT_LT(c.constraint.from + 1, 700) << "row " << c.constraint.to;
  }
}

TEST(RevisitModelTest, OnAStraightRoadOnlyTheRollLocatesTheOffset) {
  // A straight road whose heading increments carry the wheel-rotation jitter (periodic in the
  // distance travelled: its phase at one place differs between the passes) and, on the old pass,
  // a growing jitter and a drifting gyro bias. Without a bend the curvature says nothing about
  // where the passes meet, so it must not enter: the estimate is the one from the same rows
  // without any of it. (On `campus` matching the jitter's phase put offsets 45 m off.)
  const std::vector<common::DrRow> plain = TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 7);
  std::vector<common::DrRow> jittered = plain;
  for (int j = 1; j < 2 * kLap; ++j) {
    const double amplitude = common::DegToRad(0.1) * (1.0 + (j < kLap ? 2.0 * j / kLap : 0.0));
    jittered[j].heading_increment +=
        amplitude * std::sin(2.0 * common::kPi * 0.5 * j / 2.03 + 0.001 * j) +
        (j < kLap ? common::DegToRad(0.004) * j / kLap : 0.0);
  }
  for (int misplacement : {-9, 0, 7}) {
    const auto closures = Closures(kLap + 300, kLap + 340, 1, misplacement);
    const RevisitEstimate a = EstimateRevisit(closures, All(closures), plain, RevisitModelOptions());
    const RevisitEstimate b =
        EstimateRevisit(closures, All(closures), jittered, RevisitModelOptions());
    ASSERT_TRUE(a.located && b.located) << misplacement;
    EXPECT_NEAR(a.offset_rows, kLap, 0.3) << misplacement;
    EXPECT_DOUBLE_EQ(b.offset_rows, a.offset_rows) << misplacement;
    EXPECT_DOUBLE_EQ(b.offset_std_m, a.offset_std_m) << misplacement;
  }
  // Where the road bends the curvature does enter (the same jitter moves the estimate a little).
  const std::vector<common::DrRow> bend = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 1);
  std::vector<common::DrRow> bend_jittered = bend;
  for (int j = 1; j < 2 * kLap; ++j) {
    bend_jittered[j].heading_increment +=
        common::DegToRad(0.1) * std::sin(2.0 * common::kPi * 0.5 * j / 2.03);
  }
  const auto closures = Closures(kLap + 430, kLap + 520, 1, 6);
  const RevisitEstimate c = EstimateRevisit(closures, All(closures), bend, RevisitModelOptions());
  const RevisitEstimate d =
      EstimateRevisit(closures, All(closures), bend_jittered, RevisitModelOptions());
  ASSERT_TRUE(c.located && d.located);
  EXPECT_NE(c.offset_rows, d.offset_rows);
  EXPECT_NEAR(d.offset_rows, kLap, 0.3);
}

// A white read-out error on the recorded heading (row j's heading off by w_j, so its increment
// carries w_j - w_(j-1)) of 1 deg puts 0.28 deg/row of noise on the 5-row curvature means, more
// than a gentle bend's curvature: there the curvature must not enter, and the estimate is the
// roll's alone, the one from the same rows with the same noise and no bend. Without the noise the
// same bend does enter.
TEST(RevisitModelTest, HeadingReadOutNoiseKeepsAGentleBendsCurvatureOut) {
  const std::vector<common::DrRow> plain = TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 3);
  std::vector<common::DrRow> bend = plain;
  for (int j = 1; j < 2 * kLap; ++j) {
    if (j % kLap >= 300 && j % kLap < 420) bend[j].heading_increment += common::DegToRad(0.22);
  }
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, common::DegToRad(1.0));
  std::vector<double> w(2 * kLap);
  for (double& v : w) v = normal(rng);
  auto with_readout = [&](std::vector<common::DrRow> rows) {
    for (int j = 1; j < 2 * kLap; ++j) rows[j].heading_increment += w[j] - w[j - 1];
    return rows;
  };
  const auto closures = Closures(kLap + 380, kLap + 460, 1, 5);
  const RevisitModelOptions options;
  const RevisitEstimate noisy_bend =
      EstimateRevisit(closures, All(closures), with_readout(bend), options);
  const RevisitEstimate noisy_straight =
      EstimateRevisit(closures, All(closures), with_readout(plain), options);
  ASSERT_TRUE(noisy_bend.located && noisy_straight.located);
  EXPECT_DOUBLE_EQ(noisy_bend.offset_rows, noisy_straight.offset_rows);
  EXPECT_DOUBLE_EQ(noisy_bend.offset_std_m, noisy_straight.offset_std_m);
  EXPECT_NEAR(noisy_bend.offset_rows, kLap, 0.5);
  const RevisitEstimate clean_bend = EstimateRevisit(closures, All(closures), bend, options);
  const RevisitEstimate clean_straight = EstimateRevisit(closures, All(closures), plain, options);
  ASSERT_TRUE(clean_bend.located && clean_straight.located);
  EXPECT_NE(clean_bend.offset_rows, clean_straight.offset_rows);
}

TEST(RevisitModelTest, AMisplacementBeyondTheSearchIsNotLocated) {
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 1);
  const auto closures = Closures(kLap + 430, kLap + 520, 1, 40);
  const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, RevisitModelOptions());
  // Either not located (the particle's offset kept with the fallback std) or, if a minimum in
  // the window was taken, not claimed more precisely than the error it makes.
  if (e.located) {
    EXPECT_GT(e.offset_std_m, 0.3 * std::abs(e.offset_rows - kLap) * 0.5);
  } else {
    EXPECT_DOUBLE_EQ(e.offset_std_m, RevisitModelOptions().fallback_along_std_m);
  }
}

TEST(RevisitModelTest, FallsBackWhereTheProfilesAreFlat) {
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/false, /*flat_roll=*/true, 2);
  const auto closures = Closures(kLap + 300, kLap + 340, 1, 4);
  RevisitModelOptions options;
  options.min_roll_correlation = -1.0;  // a flat profile has no correlation to check
  const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, options);
  EXPECT_FALSE(e.located);
  EXPECT_DOUBLE_EQ(e.offset_rows, kLap - 4);
  EXPECT_DOUBLE_EQ(e.offset_std_m, options.fallback_along_std_m);
}

TEST(RevisitModelTest, TheFallbackStdGrowsWithTheDistanceBetweenThePasses) {
  // An offset the profiles do not locate is the particle's, whose misplacement is the DR drift
  // between the passes: the fallback std is the larger of the fixed std and that fraction of
  // the distance (796 rows of 0.5 m here).
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/false, /*flat_roll=*/true, 2);
  const auto closures = Closures(kLap + 300, kLap + 340, 1, 4);
  RevisitModelOptions options;
  options.min_roll_correlation = -1.0;
  options.fallback_along_fraction = 0.05;
  options.along_drift_fraction = 0.0;  // the offset's std alone (the drift: the test below)
  const RevisitEstimate wide = EstimateRevisit(closures, All(closures), rows, options);
  EXPECT_FALSE(wide.located);
  EXPECT_NEAR(wide.offset_std_m, 0.05 * (kLap - 4) * 0.5, 1e-9);
  options.fallback_along_fraction = 0.0;
  const RevisitEstimate fixed = EstimateRevisit(closures, All(closures), rows, options);
  EXPECT_DOUBLE_EQ(fixed.offset_std_m, options.fallback_along_std_m);
  // The constraints carry it as their along std.
  ASSERT_FALSE(wide.constraints.empty());
  EXPECT_NEAR(wide.constraints.front().marginal_std.x(), wide.offset_std_m, 1e-9);
}

TEST(RevisitModelTest, TheAlongStdGrowsWithTheDistanceFromTheRevisitsMiddle) {
  // One offset for a 200 m revisit, and the true offset drifts along it: a constraint d metres
  // from the revisit's middle has along_drift_fraction x d more along std, the middle one none.
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 5);
  const auto closures = Closures(kLap + 100, kLap + 500, 1, 0);
  RevisitModelOptions options;
  options.along_drift_fraction = 0.0;
  const RevisitEstimate fixed = EstimateRevisit(closures, All(closures), rows, options);
  options.along_drift_fraction = 0.004;
  const RevisitEstimate drifting = EstimateRevisit(closures, All(closures), rows, options);
  ASSERT_TRUE(fixed.located);
  ASSERT_GE(fixed.constraints.size(), 5u);
  ASSERT_EQ(drifting.constraints.size(), fixed.constraints.size());
  EXPECT_DOUBLE_EQ(drifting.offset_std_m, fixed.offset_std_m);
  const double middle =
      0.5 * (fixed.constraints.front().constraint.to + fixed.constraints.back().constraint.to);
  double largest = 0.0;
  for (size_t j = 0; j < fixed.constraints.size(); ++j) {
    const RevisitConstraint& a = fixed.constraints[j];
    const RevisitConstraint& b = drifting.constraints[j];
    EXPECT_NEAR(a.marginal_std.x(), fixed.offset_std_m, 1e-12);
    const double drift = 0.004 * std::abs(b.constraint.to - middle) * 0.5;
    EXPECT_NEAR(b.marginal_std.x() * b.marginal_std.x(),
                a.marginal_std.x() * a.marginal_std.x() + drift * drift, 1e-9);
    largest = std::max(largest, drift);
    // The cross-track std is not touched (straight road: no heading coupling either).
    EXPECT_NEAR(b.marginal_std.y(), a.marginal_std.y(), 1e-12);
  }
  EXPECT_GT(largest, 0.3);  // the ends, ~190 m from the middle: 0.38 m
}

TEST(RevisitModelTest, RejectsARevisitWhoseRollDisagrees) {
  const std::vector<common::DrRow> rows =
      TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 3, /*scramble_second_roll=*/true);
  const auto closures = Closures(kLap + 300, kLap + 400, 1, 0);
  const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, RevisitModelOptions());
  EXPECT_TRUE(e.inconsistent);
  EXPECT_NE(e.reason.find("roll correlation"), std::string::npos) << e.reason;
}

TEST(RevisitModelTest, InformationDoesNotGrowWithTheClosures) {
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 4);
  RevisitModelOptions options;
  options.along_drift_fraction = 0.0;  // one offset, exactly (the drift: its own test)
  double along_information[2] = {0.0, 0.0};
  double along_std[2] = {0.0, 0.0};
  size_t constraints[2] = {0, 0};
  const int every[2] = {1, 5};  // 161 closures or 33 over the same 80 m
  for (int run = 0; run < 2; ++run) {
    const auto closures = Closures(kLap + 200, kLap + 360, every[run], 3);
    const RevisitEstimate e = EstimateRevisit(closures, All(closures), rows, options);
    ASSERT_FALSE(e.inconsistent) << e.reason;
    constraints[run] = e.constraints.size();
    along_std[run] = e.offset_std_m;
    for (const RevisitConstraint& c : e.constraints) {
      // Along-track information of the constraint alone (heading marginalised out).
      const Eigen::Matrix3d covariance = c.constraint.information.inverse();
      along_information[run] += 1.0 / covariance(0, 0);
      EXPECT_EQ(c.share, static_cast<int>(e.constraints.size()));
    }
  }
  // A constraint every 40 rows over 160 rows whatever the number of closures, and together they
  // carry one measurement's along-track information.
  EXPECT_EQ(constraints[0], 5u);
  EXPECT_EQ(constraints[1], 5u);
  for (int run = 0; run < 2; ++run) {
    EXPECT_NEAR(along_information[run] * along_std[run] * along_std[run], 1.0, 1e-6);
  }
}

TEST(RevisitModelTest, HeadingStdGrowsWhereThePassesTakeDifferentLines) {
  // The second pass wiggles (6 deg out and back over 20 m) where the first drove straight: near
  // the wiggle the passes' true headings differ at one place, and the constraints there say so.
  std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/false, /*flat_roll=*/false, 6);
  for (int j = kLap + 280; j < kLap + 300; ++j) rows[j].heading_increment += common::DegToRad(0.3);
  for (int j = kLap + 300; j < kLap + 320; ++j) rows[j].heading_increment -= common::DegToRad(0.3);
  const auto closures = Closures(kLap + 160, kLap + 400, 1, 2);
  RevisitModelOptions options;
  const RevisitEstimate with_window = EstimateRevisit(closures, All(closures), rows, options);
  options.heading_window_rows = 0;
  const RevisitEstimate without = EstimateRevisit(closures, All(closures), rows, options);
  ASSERT_FALSE(with_window.inconsistent) << with_window.reason;
  ASSERT_EQ(with_window.constraints.size(), without.constraints.size());
  int near = 0, far = 0;
  for (size_t c = 0; c < with_window.constraints.size(); ++c) {
    const RevisitConstraint& a = with_window.constraints[c];
    const RevisitConstraint& b = without.constraints[c];
    const int row = a.constraint.to - kLap;
    // Without the window: the floor (a straight road, no curvature coupling).
    EXPECT_NEAR(common::RadToDeg(b.marginal_std.z()), 0.3, 0.05) << "row " << row;
    if (row >= 280 && row <= 320) {
      ++near;
      EXPECT_GT(common::RadToDeg(a.marginal_std.z()), 1.0) << "row " << row;
    } else if (row < 265 || row > 335) {
      ++far;
      EXPECT_NEAR(common::RadToDeg(a.marginal_std.z()), 0.3, 0.1) << "row " << row;
    }
    // The graph's information carries the same extra heading variance.
    const Eigen::Matrix3d cov = a.constraint.information.inverse();
    EXPECT_NEAR(std::sqrt(cov(2, 2)), a.marginal_std.z(), common::DegToRad(0.02));
  }
  EXPECT_GE(near, 1);
  EXPECT_GE(far, 2);
}

TEST(RevisitModelTest, SmootherUsesTheRevisitModelByDefault) {
  EXPECT_EQ(BackendOptions().constraint_model, ConstraintModel::kRevisit);
  // Two passes, closures at every row of the second pass's middle: one revisit, a handful of
  // constraints, the closure reports all belonging to it.
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 5);
  const auto closures = Closures(kLap + 430, kLap + 520, 1, 6);
  Smoother smoother(BackendOptions(), rows, static_cast<int>(rows.size()), 0.0, 0.05,
                    common::DegToRad(0.05));
  smoother.Finish(closures);
  EXPECT_EQ(smoother.closure_reports().size(), closures.size());
  EXPECT_EQ(smoother.loops().size(), 3u);  // rows 1230, 1270, 1310 (the last, 1320, is too near)
  for (const ClosureReport& r : smoother.closure_reports()) {
    EXPECT_EQ(r.revisit, 0);
    EXPECT_TRUE(r.located);
    EXPECT_EQ(r.status, "used");
    EXPECT_NEAR(r.closure.row - r.matched_position, kLap, 0.3);
  }
}

// The closures of a false revisit: the second pass's rows [first, last] matched to the first
// pass 200 rows (100 m) before the truth.
std::vector<common::LoopClosure> WithFalseRevisit(const std::vector<common::LoopClosure>& true_ones,
                                                  int first, int last) {
  std::vector<common::LoopClosure> closures = Closures(first, last, 1, -200);
  closures.insert(closures.end(), true_ones.begin(), true_ones.end());
  std::sort(closures.begin(), closures.end(),
            [](const auto& a, const auto& b) { return a.row < b.row; });
  return closures;
}

// Per revisit, the final graph's constraints (smoother.loops()): in it, rejected.
std::vector<std::pair<int, int>> GraphTally(const Smoother& smoother) {
  std::vector<std::pair<int, int>> tally(smoother.revisit_reports().size(), {0, 0});
  for (const LoopReport& l : smoother.loops()) {
    tally[l.revisit].first += 1;
    tally[l.revisit].second += l.rejected ? 1 : 0;
  }
  return tally;
}

TEST(RevisitModelTest, RevisitReportsSayWhatTheGraphDidWithEachRevisit) {
  // A true revisit and a false one (100 m off) that the model lets through (its profile checks
  // off): the graph uses the first and rejects every constraint of the second, and the reports
  // (revisits.csv) say so, each the status of its closures in loops.csv.
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 5);
  const auto true_closures = Closures(kLap + 430, kLap + 520, 1, 6);
  const auto closures = WithFalseRevisit(true_closures, kLap + 200, kLap + 300);
  BackendOptions options;
  options.revisit.min_roll_correlation = -1.0;
  options.revisit.max_curvature_rms_rad = common::DegToRad(90.0);
  Smoother smoother(options, rows, static_cast<int>(rows.size()), 0.0, 0.05,
                    common::DegToRad(0.05));
  smoother.Finish(closures);
  const std::vector<RevisitReport>& reports = smoother.revisit_reports();
  ASSERT_EQ(reports.size(), 2u);
  const RevisitReport& wrong = reports[0];
  const RevisitReport& right = reports[1];
  EXPECT_EQ(wrong.first_row, kLap + 200);
  EXPECT_EQ(wrong.last_row, kLap + 300);
  EXPECT_EQ(wrong.num_closures, 101);
  EXPECT_EQ(wrong.status, "rejected");
  EXPECT_EQ(wrong.reason, "chi2 gate");
  EXPECT_EQ(right.status, "used");
  EXPECT_EQ(right.reason, "agrees");
  EXPECT_TRUE(right.located);
  EXPECT_NEAR(right.offset_rows, kLap, 0.3);
  EXPECT_NEAR(right.old_first_row, kLap + 430 - right.offset_rows, 1e-9);
  EXPECT_NEAR(right.particle_offset_rows, kLap - 6, 1e-9);
  EXPECT_GT(right.roll_correlation, 0.95);
  EXPECT_EQ(right.lane_offset_m, 0.0);
  EXPECT_GT(right.weight, 0.5);
  // The counts are the final graph's.
  const std::vector<std::pair<int, int>> tally = GraphTally(smoother);
  for (size_t u = 0; u < reports.size(); ++u) {
    EXPECT_GT(reports[u].num_constraints, 0);
    EXPECT_EQ(reports[u].num_in_graph, tally[u].first) << u;
    EXPECT_EQ(reports[u].num_rejected, tally[u].second) << u;
  }
  EXPECT_EQ(wrong.num_rejected, wrong.num_in_graph);
  EXPECT_EQ(right.num_rejected, 0);
  for (const ClosureReport& c : smoother.closure_reports()) {
    EXPECT_EQ(c.status, reports[c.revisit].status) << c.closure.row;
  }
  // revisits.csv: a header and one line per revisit, ending in its status and reason.
  std::ostringstream csv;
  WriteRevisitsCsv(csv, reports);
  std::istringstream lines(csv.str());
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("revisit,first_row,last_row,old_first_row,old_last_row,", 0), 0u);
  EXPECT_EQ(line.substr(line.size() - 14), ",status,reason");
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("0,1000,1100,", 0), 0u) << line;
  EXPECT_NE(line.find(",rejected,chi2 gate"), std::string::npos) << line;
  std::getline(lines, line);
  EXPECT_EQ(line.rfind("1,1230,1320,", 0), 0u) << line;
  EXPECT_NE(line.find(",located,"), std::string::npos) << line;
  EXPECT_NE(line.find(",used,agrees"), std::string::npos) << line;
  EXPECT_FALSE(std::getline(lines, line));
}

TEST(RevisitModelTest, RevisitReportsNameTheCheckThatFoundARevisitInconsistent) {
  // The same false revisit with the model's checks on: its roll disagrees, no constraint.
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 5);
  const auto closures =
      WithFalseRevisit(Closures(kLap + 430, kLap + 520, 1, 6), kLap + 200, kLap + 300);
  Smoother smoother(BackendOptions(), rows, static_cast<int>(rows.size()), 0.0, 0.05,
                    common::DegToRad(0.05));
  smoother.Finish(closures);
  const std::vector<RevisitReport>& reports = smoother.revisit_reports();
  ASSERT_EQ(reports.size(), 2u);
  EXPECT_EQ(reports[0].status, "inconsistent");
  EXPECT_EQ(reports[0].reason, "roll correlation");
  EXPECT_LT(reports[0].roll_correlation, BackendOptions().revisit.min_roll_correlation);
  EXPECT_EQ(reports[0].num_constraints, 0);
  EXPECT_EQ(reports[0].num_in_graph, 0);
  EXPECT_EQ(reports[0].weight, 0.0);
  EXPECT_EQ(reports[1].status, "used");
  EXPECT_EQ(GraphTally(smoother)[1].first, reports[1].num_in_graph);
}

TEST(RevisitModelTest, TheFinalSolveLocatesTwoRevisitsOfTheSamePassesEach) {
  // Two short revisits of the same two passes 120 rows apart, the particle's misplacement
  // different in each: each revisit takes its own offset, near the truth's.
  const std::vector<common::DrRow> rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 5);
  std::vector<common::LoopClosure> closures = Closures(kLap + 430, kLap + 470, 1, 6);
  for (const common::LoopClosure& c : Closures(kLap + 590, kLap + 630, 1, 2)) closures.push_back(c);
  BackendOptions options;
  Smoother smoother(options, rows, static_cast<int>(rows.size()), 0.0, 0.05,
                    common::DegToRad(0.05));
  smoother.Finish(closures);
  ASSERT_EQ(smoother.closure_reports().size(), closures.size());
  const ClosureReport& a = smoother.closure_reports().front();
  const ClosureReport& b = smoother.closure_reports().back();
  EXPECT_NE(a.revisit, b.revisit);
  EXPECT_NEAR(a.closure.row - a.matched_position, kLap, 0.5);
  EXPECT_NEAR(b.closure.row - b.matched_position, kLap, 0.5);
}

// Two revisits of one pass pair whose particle is 40 rows off, beyond each one's own search
// (+-30 rows) but within the pair's (+-46 rows, 6 % of the offset): the units as the smoother
// holds them.
struct PairOfRevisits {
  std::vector<common::DrRow> rows;
  std::vector<common::LoopClosure> closures;
  std::vector<RevisitSpan> spans;
  std::vector<ConstraintUnit> units;
  RevisitModelOptions options;

  PairOfRevisits(bool scramble_second_roll, int second_first_row) {
    options.lag_fraction = 0.06;
    options.max_lag_rows = 30;
    rows = TwoPasses(/*with_bend=*/true, /*flat_roll=*/false, 7, scramble_second_roll);
    closures = Closures(kLap + 200, kLap + 260, 1, 40);
    for (const common::LoopClosure& c : Closures(second_first_row, second_first_row + 80, 1, 40)) {
      closures.push_back(c);
    }
    if (closures.back().row >= static_cast<int>(rows.size())) {
      throw std::logic_error("PairOfRevisits: a closure beyond the two passes' rows");
    }
    spans = GroupRevisits(closures, options);
    for (const RevisitSpan& span : spans) {
      ConstraintUnit unit;
      unit.revisit = EstimateRevisit(closures, span, rows, options);
      for (const RevisitConstraint& rc : unit.revisit.constraints) {
        unit.constraints.push_back(rc.constraint);
      }
      unit.snapped.resize(unit.constraints.size());
      unit.rejected.assign(unit.constraints.size(), false);
      units.push_back(unit);
    }
  }
  std::vector<ConstraintUnit*> pointers() {
    std::vector<ConstraintUnit*> out;
    for (ConstraintUnit& u : units) out.push_back(&u);
    return out;
  }
};

TEST(RevisitModelTest, APassPairsJointOffsetLocatesRevisitsBeyondTheirOwnSearch) {
  PairOfRevisits pair(/*scramble_second_roll=*/false, kLap + 450);
  ASSERT_EQ(pair.spans.size(), 2u);
  for (const ConstraintUnit& u : pair.units) {
    ASSERT_FALSE(u.revisit.located && !u.revisit.inconsistent) << u.revisit.offset_rows;
  }
  EXPECT_EQ(SearchPassPairs(pair.closures, pair.spans, pair.rows, pair.options, pair.pointers()),
            2);
  for (const ConstraintUnit& u : pair.units) {
    EXPECT_TRUE(u.revisit.located);
    EXPECT_TRUE(u.revisit.pair_located);
    EXPECT_FALSE(u.revisit.inconsistent);
    EXPECT_NEAR(u.revisit.offset_rows, kLap, 0.5);
    EXPECT_LT(u.revisit.offset_std_m, 2.0);
    EXPECT_EQ(u.constraints.size(), u.revisit.constraints.size());
    EXPECT_EQ(u.rejected.size(), u.constraints.size());
  }
}

TEST(RevisitModelTest, APassPairSearchNeedsTwoRevisitsThatAgree) {
  // The second revisit 420 rows after the first ended: another pass pair, each alone.
  PairOfRevisits apart(/*scramble_second_roll=*/false, kLap + 260 + kPassPairGapRows + 20);
  ASSERT_EQ(apart.spans.size(), 2u);
  for (const ConstraintUnit& u : apart.units) ASSERT_FALSE(u.revisit.located);
  EXPECT_EQ(SearchPassPairs(apart.closures, apart.spans, apart.rows, apart.options,
                            apart.pointers()),
            0);
  // Both in one pair, but the second pass's roll is another road's: no joint minimum.
  PairOfRevisits scrambled(/*scramble_second_roll=*/true, kLap + 450);
  const std::vector<ConstraintUnit> before = scrambled.units;
  EXPECT_EQ(SearchPassPairs(scrambled.closures, scrambled.spans, scrambled.rows,
                            scrambled.options, scrambled.pointers()),
            0);
  for (size_t u = 0; u < before.size(); ++u) {
    EXPECT_EQ(scrambled.units[u].revisit.offset_rows, before[u].revisit.offset_rows);
    EXPECT_FALSE(scrambled.units[u].revisit.pair_located);
  }
}

TEST(RevisitModelTest, IncrementalGroupingEqualsGroupingTheWholeList) {
  // Lineages that grow and switch at random places (the kept prefix of any length), with
  // interleaved passes (two offsets at once), gaps and offset jumps.
  common::Rng rng(11);
  RevisitModelOptions options;
  std::vector<common::LoopClosure> list;
  RevisitGrouping grouping;
  int row = 200;
  for (int step = 0; step < 400; ++step) {
    size_t keep = list.size();
    if (!list.empty() && rng.Uniform() < 0.2) {
      keep = static_cast<size_t>(rng.Uniform() * static_cast<double>(list.size()));
      list.resize(keep);
      row = list.empty() ? 200 : list.back().row;
    }
    const int added = 1 + static_cast<int>(rng.Uniform() * 6);
    for (int a = 0; a < added; ++a) {
      row += 1 + static_cast<int>(rng.Uniform() * (rng.Uniform() < 0.1 ? 30 : 8));
      const int offset = (rng.Uniform() < 0.5 ? 150 : 400) + static_cast<int>(rng.Uniform() * 14);
      list.push_back({row, row - offset, 0.8, 3});
    }
    grouping.Update(list, keep, options);
    const std::vector<RevisitSpan> whole = GroupRevisits(list, options);
    ASSERT_EQ(grouping.spans().size(), whole.size()) << "step " << step;
    for (size_t u = 0; u < whole.size(); ++u) {
      ASSERT_EQ(grouping.spans()[u].members, whole[u].members) << "step " << step << " span " << u;
    }
    for (int u : grouping.changed()) ASSERT_LT(u, static_cast<int>(whole.size()));
  }
}

}  // namespace
}  // namespace wheelslam::backend
