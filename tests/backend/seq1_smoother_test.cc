// Real data without the front-end: the closures the reference filter accepted on Seq. 1 (one
// zero-noise particle) fed to the Smoother row by row; lap consistency of DR and smoothed.
#include <gtest/gtest.h>

#include "backend/smoother.h"
#include "common/angles.h"
#include "tests/backend/lap_consistency.h"
#include "tests/backend/seq1_data.h"

namespace wheelslam::backend {
namespace {

// The lap consistency of the smoothed trajectory (and the rejections) with the given model.
void CheckSeq1(ConstraintModel model, double max_rms, double max_p95, double max_rejected_share) {
  if (!testing::Seq1Available()) {
    GTEST_SKIP() << "shared data absent: " << testing::Seq1Dir();
  }
  const common::DrSequence seq = common::ReadDrFile(testing::Seq1Dir() + "/wheel-ins_DR.bin");
  const std::vector<common::LoopClosure> closures =
      testing::ReadReferenceClosures(testing::Seq1Dir() + "/reference_events_default.csv");
  ASSERT_EQ(closures.size(), 239u);
  const int n = static_cast<int>(seq.rows.size() * 0.5);
  ASSERT_EQ(n, 5848);
  BackendOptions options;
  options.constraint_model = model;
  // The odometry noise of a run with config/seq1.yaml: the front-end's motion noise (the
  // reference's 0.05 and 0.05 deg per row).
  Smoother smoother(options, seq.rows, n, common::DegToRad(27.58), 0.05, common::DegToRad(0.05));
  std::vector<common::LoopClosure> lineage;
  size_t next = 0;
  for (int row = 0; row < n; ++row) {
    while (next < closures.size() && closures[next].row <= row) lineage.push_back(closures[next++]);
    smoother.Update(row, lineage);
  }
  smoother.Finish(lineage);
  std::vector<double> times(n);
  for (int i = 0; i < n; ++i) times[i] = seq.rows[i].time;
  const testing::LapConsistency dr =
      testing::ComputeLapConsistency(times, smoother.dead_reckoning());
  const testing::LapConsistency smoothed = testing::ComputeLapConsistency(times, smoother.poses());
  ::testing::Test::RecordProperty("dr_rms", std::to_string(dr.rms));
  ::testing::Test::RecordProperty("smoothed_rms", std::to_string(smoothed.rms));
  std::cout << "lap consistency [m] DR rms " << dr.rms << " median " << dr.median << " p95 "
            << dr.p95 << "; smoothed rms " << smoothed.rms << " median " << smoothed.median
            << " p95 " << smoothed.p95 << " (" << smoothed.count << " poses)\n";
  EXPECT_NEAR(dr.rms, 2.92, 0.01);  // issue 2 quotes 2.92 m for the reference DR
  EXPECT_LT(smoothed.rms, max_rms);
  EXPECT_LT(smoothed.p95, max_p95);
  EXPECT_TRUE(smoother.solves().back().converged);
  int rejected = 0;
  for (const LoopReport& loop : smoother.loops()) rejected += loop.rejected ? 1 : 0;
  EXPECT_LE(rejected, max_rejected_share * static_cast<double>(smoother.loops().size()));
}

TEST(Seq1SmootherTest, ReferenceClosuresMakeTheLapsConsistentClosureModel) {
  CheckSeq1(ConstraintModel::kClosure, 0.55, 1.2, 0.05);  // measured 0.472 m, p95 1.06 m
}

// The revisit model gives each revisit one measurement's weight: the laps are snapped together
// less tightly than with the closure model (which counts every closure of a revisit as
// independent), so lap consistency, which rewards snapping, reads higher; accuracy against ground
// truth is what it is tuned for (docs/experiments/backend-closure-model.md).
TEST(Seq1SmootherTest, ReferenceClosuresMakeTheLapsConsistentRevisitModel) {
  // Measured 0.719 m, p95 1.46 m (without the bias states 0.683 m, p95 1.40 m; with the motion
  // noise of the golden test, 0 and the floors, it was 0.615 m: then the bias states are the
  // odometry's only freedom, 0.813 m).
  CheckSeq1(ConstraintModel::kRevisit, 0.8, 1.6, 0.3);
}

}  // namespace
}  // namespace wheelslam::backend
