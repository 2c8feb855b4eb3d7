// Real data without the front-end: the closures the reference filter accepted on Seq. 1 (one
// zero-noise particle) fed to the Smoother row by row; lap consistency of DR and smoothed.
#include <gtest/gtest.h>

#include "backend/smoother.h"
#include "common/angles.h"
#include "tests/backend/lap_consistency.h"
#include "tests/backend/seq1_data.h"

namespace wheelslam::backend {
namespace {

TEST(Seq1SmootherTest, ReferenceClosuresMakeTheLapsConsistent) {
  if (!testing::Seq1Available()) {
    GTEST_SKIP() << "shared data absent: " << testing::Seq1Dir();
  }
  const common::DrSequence seq = common::ReadDrFile(testing::Seq1Dir() + "/wheel-ins_DR.bin");
  const std::vector<common::LoopClosure> closures =
      testing::ReadReferenceClosures(testing::Seq1Dir() + "/reference_events_default.csv");
  ASSERT_EQ(closures.size(), 239u);
  const int n = static_cast<int>(seq.rows.size() * 0.5);
  ASSERT_EQ(n, 5848);
  Smoother smoother(BackendOptions(), seq.rows, n, common::DegToRad(27.58), 0.0, 0.0);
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
  RecordProperty("dr_rms", std::to_string(dr.rms));
  RecordProperty("smoothed_rms", std::to_string(smoothed.rms));
  std::cout << "lap consistency [m] DR rms " << dr.rms << " median " << dr.median << " p95 "
            << dr.p95 << "; smoothed rms " << smoothed.rms << " median " << smoothed.median
            << " p95 " << smoothed.p95 << " (" << smoothed.count << " poses)\n";
  EXPECT_NEAR(dr.rms, 2.92, 0.01);  // issue 2 quotes 2.92 m for the reference DR
  EXPECT_LT(smoothed.rms, 0.55);    // measured 0.477 m
  EXPECT_LT(smoothed.p95, 1.2);
  EXPECT_TRUE(smoother.solves().back().converged);
  int rejected = 0;
  for (const LoopReport& loop : smoother.loops()) rejected += loop.rejected ? 1 : 0;
  EXPECT_LT(rejected, static_cast<int>(smoother.loops().size()) / 20);
}

}  // namespace
}  // namespace wheelslam::backend
