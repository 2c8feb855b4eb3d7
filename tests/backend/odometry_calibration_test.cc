// The odometry's heading noise from the run's revisits: the variance factor's estimator on
// synthetic innovations, the pass pairs, the rule that applies it, the along share of a pass
// pair's fallback revisits, and the Smoother measuring a quiet and a drifting gyro on the
// synthetic circuit.
#include "backend/odometry_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "backend/pass_pairs.h"
#include "backend/se2_covariance.h"
#include "backend/smoother.h"
#include "common/angles.h"
#include "common/random.h"
#include "tests/backend/synthetic_circuit.h"

namespace wheelslam::backend {
namespace {

std::vector<HeadingInnovation> Synthetic(double f, int n, uint64_t seed) {
  common::Rng rng(seed);
  std::vector<HeadingInnovation> out;
  for (int i = 0; i < n; ++i) {
    HeadingInnovation h;
    h.new_row = 1000 * i;          // far apart: a pass pair each
    h.offset_rows = 600 + 7 * i;
    h.model_variance = 1e-4 * (1.0 + 0.1 * (i % 10));
    h.measurement_variance = 1e-6;
    h.innovation_rad = std::sqrt(f * h.model_variance + h.measurement_variance) * rng.Normal();
    out.push_back(h);
  }
  return out;
}

TEST(OdometryCalibrationTest, TheFactorOfSyntheticInnovationsIsRecovered) {
  for (double f : {0.05, 1.0, 6.0}) {
    const VarianceFactor v = EstimateVarianceFactor(Synthetic(f, 3000, 7));
    EXPECT_NEAR(std::log(v.factor), std::log(f), 0.1) << f;
    EXPECT_EQ(v.revisits, 3000);
    EXPECT_EQ(v.pass_pairs, 3000);
    EXPECT_FALSE(v.at_search_bound);
    EXPECT_GT(v.log_std, 0.0);
    EXPECT_LT(v.log_std, 0.05);
  }
  // Innovations far inside their measurement noise put the factor at the search bound.
  std::vector<HeadingInnovation> quiet = Synthetic(1.0, 50, 3);
  for (HeadingInnovation& h : quiet) {
    h.innovation_rad = 0.0;
    h.measurement_variance = 1.0;
  }
  EXPECT_TRUE(EstimateVarianceFactor(quiet).at_search_bound);
  EXPECT_EQ(EstimateVarianceFactor({}).factor, 1.0);
}

TEST(OdometryCalibrationTest, RevisitsOfOnePassPairCountOnce) {
  std::vector<HeadingInnovation> v(4);
  // Three revisits of one pass pair (offset 1000 +- 2 %, gaps of at most 400 rows) ...
  v[0].new_row = 5000, v[0].offset_rows = 1000;
  v[1].new_row = 5300, v[1].offset_rows = 1015;
  v[2].new_row = 5650, v[2].offset_rows = 990;
  // ... and one 401 rows after the last: a new pair.
  v[3].new_row = 6051, v[3].offset_rows = 1000;
  EXPECT_EQ(CountPassPairs(v), 2);
  v[3].new_row = 6050;
  EXPECT_EQ(CountPassPairs(v), 1);
  // Beyond 2 %: its own pair, and the next one is then 650 rows after the first pair's last.
  v[1].offset_rows = 1030;
  EXPECT_EQ(CountPassPairs(v), 3);
  EXPECT_TRUE(ContinuesPassPair(100, 50.0, 0, 40.0));   // at least 12 rows of tolerance
  EXPECT_FALSE(ContinuesPassPair(100, 53.0, 0, 40.0));
}

TEST(OdometryCalibrationTest, OnlyADeterminedFactorTightensTheModel) {
  VarianceFactor v;
  v.factor = 0.3;
  v.log_std = 0.5;  // 0.3 x e^(2 x 0.5) = 0.82: the configured model is rejected at 2 sigma
  v.pass_pairs = kMinCalibrationPassPairs;
  EXPECT_EQ(OdometryScaleOf(v), 0.3);
  v.log_std = 0.7;  // 0.3 x e^1.4 = 1.22: it is not
  EXPECT_EQ(OdometryScaleOf(v), 1.0);
  v.log_std = 0.5;
  v.pass_pairs = kMinCalibrationPassPairs - 1;
  EXPECT_EQ(OdometryScaleOf(v), 1.0);
  v.pass_pairs = 10;
  v.factor = 4.0;  // a wider model is not taken
  EXPECT_EQ(OdometryScaleOf(v), 1.0);
  v.factor = 1e-3;
  EXPECT_EQ(OdometryScaleOf(v), kMinHeadingVarianceFactor);
  v.at_search_bound = true;
  EXPECT_EQ(OdometryScaleOf(v), 1.0);
}

ConstraintUnit UnitAt(int first_row, int last_row, double offset_rows, int constraints) {
  ConstraintUnit unit;
  unit.revisit.first_row = first_row;
  unit.revisit.last_row = last_row;
  unit.revisit.offset_rows = offset_rows;
  for (int j = 0; j < constraints; ++j) {
    common::RelativePoseConstraint c;
    c.from = first_row + 40 * j - static_cast<int>(offset_rows);
    c.to = first_row + 40 * j;
    // along 0.3 m, cross 0.4 m with the revisit's own count, heading 0.3 deg
    c.information = Eigen::Vector3d(1.0 / (0.09 * constraints), 1.0 / (0.16 * constraints),
                                    1.0 / std::pow(common::DegToRad(0.3), 2))
                        .asDiagonal();
    unit.constraints.push_back(c);
    SnappedConstraint snapped;
    snapped.information.setIdentity();
    snapped.from_node_row = 0;
    unit.snapped.push_back(snapped);
  }
  unit.rejected.assign(constraints, false);
  return unit;
}

// Runs the revisit model's Smoother over the circuit with the given per-row heading noise of
// the model, online as the front-end would feed it.
FinalGraph RunCircuit(const testing::SyntheticCircuit& world, BackendOptions options,
                             double model_heading_std_rad, Smoother** out) {
  const int n = static_cast<int>(world.rows.size());
  options.heading_drift_std_rad_per_m = 0.0;
  *out = new Smoother(options, world.rows, n, world.initial_heading, 0.002,
                      model_heading_std_rad);
  std::vector<common::LoopClosure> lineage;
  size_t next = 0;
  for (int row = 0; row < n; ++row) {
    while (next < world.closures.size() && world.closures[next].row <= row) {
      lineage.push_back(world.closures[next++]);
    }
    (*out)->Update(row, lineage);
  }
  (*out)->Finish(lineage);
  return (*out)->final_graph();
}

TEST(OdometryCalibrationTest, TheSmootherMeasuresTheGyroItIsGiven) {
  // The circuit's gyro: white noise 2e-4 rad per row, no bias. A model of 2e-3 rad per row is
  // 100 x its variance: the revisits say so, and the final solve tightens the model.
  const testing::SyntheticCircuit world(6, 5, /*gyro_bias_rad_per_row=*/0.0);
  Smoother* smoother = nullptr;
  const FinalGraph loose = RunCircuit(world, BackendOptions(), 2e-3, &smoother);
  EXPECT_GE(loose.heading_noise_estimate.pass_pairs, kMinCalibrationPassPairs);
  EXPECT_LT(loose.heading_noise_estimate.factor, 0.1);
  EXPECT_GT(loose.heading_noise_estimate.factor, 0.002);
  EXPECT_EQ(loose.heading_noise_factor, OdometryScaleOf(loose.heading_noise_estimate));
  EXPECT_LT(loose.heading_noise_factor, 0.1);
  const std::vector<common::Pose2> calibrated = smoother->poses();
  delete smoother;
  // The key off: the configured noise stays, and the output is another.
  BackendOptions fixed;
  fixed.heading_noise_from_revisits = false;
  const FinalGraph kept = RunCircuit(world, fixed, 2e-3, &smoother);
  EXPECT_EQ(kept.heading_noise_factor, 1.0);
  EXPECT_NEAR(kept.heading_noise_estimate.factor, loose.heading_noise_estimate.factor, 1e-12);
  EXPECT_NE(smoother->poses().back().north, calibrated.back().north);
  delete smoother;
  // A gyro with a bias of 2e-3 rad per row drifts far more than a 2e-4 model: not widened.
  const testing::SyntheticCircuit biased(6, 5, /*gyro_bias_rad_per_row=*/2e-3);
  const FinalGraph drifting = RunCircuit(biased, BackendOptions(), 2e-4, &smoother);
  EXPECT_GT(drifting.heading_noise_estimate.factor, 1.0);
  EXPECT_EQ(drifting.heading_noise_factor, 1.0);
  delete smoother;
}

}  // namespace
}  // namespace wheelslam::backend

namespace wheelslam::backend {
namespace {

TEST(PassPairsTest, UnlocatedRevisitsOfOnePassPairShareTheirAlongError) {
  // One pass pair: a located revisit (1 constraint) and two unlocated ones (2 + 1), whose along
  // error (the particle's misplacement the fallback keeps) is one error for all three.
  ConstraintUnit located = UnitAt(2000, 2050, 1000.0, 1), a = UnitAt(2100, 2150, 1001.0, 2),
                 b = UnitAt(2200, 2240, 1002.0, 1);
  located.revisit.located = true;
  Eigen::Matrix3d along = Eigen::Matrix3d::Zero();
  along(0, 0) = 100.0;  // a 10 m fallback std
  along(0, 2) = along(2, 0) = 0.5;
  along(2, 2) = 0.0026;
  for (ConstraintUnit* u : {&located, &a, &b}) {
    u->revisit.constraints.resize(u->constraints.size());
    for (RevisitConstraint& rc : u->revisit.constraints) rc.along_covariance = along;
  }
  const Eigen::Matrix3d before_a = SymmetricInverse(a.constraints[0].information);
  const Eigen::Matrix3d before_located = SymmetricInverse(located.constraints[0].information);
  EXPECT_EQ(ShareFallbackAlongErrors({&located, &a, &b}), 1);
  EXPECT_EQ(located.along_share, 1);
  EXPECT_EQ(a.along_share, 3);
  EXPECT_EQ(b.along_share, 3);
  // a: along counted 3 instead of 2 times, and snapped again; the cross-track stays its own.
  EXPECT_TRUE(SymmetricInverse(a.constraints[0].information).isApprox(before_a + along, 1e-9));
  EXPECT_EQ(a.snapped[0].from_node_row, -1);
  // The located revisit keeps its own information and snapped form.
  EXPECT_TRUE(SymmetricInverse(located.constraints[0].information).isApprox(before_located, 1e-12));
  EXPECT_EQ(located.snapped[0].from_node_row, 0);
  // Again: applied once.
  a.snapped[0].from_node_row = 7;
  ShareFallbackAlongErrors({&located, &a, &b});
  EXPECT_TRUE(SymmetricInverse(a.constraints[0].information).isApprox(before_a + along, 1e-9));
  EXPECT_EQ(a.snapped[0].from_node_row, 7);
  // b moves 401 rows on: the pair splits, each goes back to its own count.
  b.revisit.first_row = 2150 + kPassPairGapRows + 1;
  EXPECT_EQ(ShareFallbackAlongErrors({&located, &a, &b}), 2);
  EXPECT_EQ(a.along_share, 2);
  EXPECT_EQ(b.along_share, 1);
  EXPECT_TRUE(SymmetricInverse(a.constraints[0].information).isApprox(before_a, 1e-9));
}

}  // namespace
}  // namespace wheelslam::backend
