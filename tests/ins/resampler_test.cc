// The resampling to DR rows against the simulator's own dr.bin: the true track of the simulated
// wheel-IMU drive (distance, heading, bank at every IMU sample), resampled every 0.5 m, gives the
// rows the simulator writes when its Wheel-INS error model is switched off.
#include <gtest/gtest.h>

#include <cmath>

#include "common/angles.h"
#include "common/error.h"
#include "ins/dr_resampler.h"
#include "sim_helpers.h"

namespace wheelslam::ins {
namespace {

TEST(DrResampler, TrueTrackGivesTheSimulatorsDrRows) {
  const simulation::Scenario sc = testing::LoadScenario(
      "default", {"plan.laps=1", "errors.distance_scale_std=0", "errors.heading_drift_deg_per_100m=0",
                  "errors.heading_bias_std_deg_per_100m=0",
                  "errors.angle_random_walk_deg_per_sqrt_h=0", "errors.heading_jitter_deg=0",
                  "errors.roll_slow_std_deg=0", "errors.roll_fast_std_deg=0",
                  "errors.roll_white_std_deg=0"});
  const simulation::SimulationResult dr = simulation::Simulate(sc);
  const simulation::ImuSynthesisResult imu =
      simulation::SynthesizeImu(sc, testing::CleanImu(), 1);
  Track track;
  for (const simulation::ImuTruth& t : imu.truth) {
    track.time.push_back(t.time);
    track.distance.push_back(t.distance);
    const double h = t.heading;
    track.heading.push_back(track.heading.empty()
                                ? h
                                : track.heading.back() + common::WrapAngle(h - track.heading.back()));
    track.roll.push_back(-t.bank);  // FRD roll
  }
  DrOutputOptions options;  // 0.5 m, Butterworth 4 at 0.04, roll sign -1
  const std::vector<common::DrRow> rows = ResampleToDr(track, options, "truth");
  // Row 0 of ours is the first IMU sample (the static start), the simulator's the start of the
  // drive; from row 1 on both are the instants 0.5 m apart.
  ASSERT_GE(rows.size(), dr.dr.size());
  EXPECT_NEAR(common::WrapAngle(rows[0].heading_increment - dr.dr[0].heading_increment), 0.0, 1e-9);
  double worst_time = 0.0, worst_heading = 0.0, worst_roll = 0.0;
  for (size_t i = 1; i < dr.dr.size(); ++i) {
    worst_time = std::max(worst_time, std::abs(rows[i].time - dr.dr[i].time));
    worst_heading =
        std::max(worst_heading, std::abs(rows[i].heading_increment - dr.dr[i].heading_increment));
    EXPECT_EQ(rows[i].distance, 0.5);
    if (i > 30 && i + 30 < dr.dr.size()) {  // the filter's end transients differ at row 0
      worst_roll = std::max(worst_roll, std::abs(rows[i].roll - dr.dr[i].roll));
    }
  }
  EXPECT_LT(worst_time, 1e-3);
  EXPECT_LT(worst_heading, 5e-5);  // heading linear in time over 5 ms
  EXPECT_LT(common::RadToDeg(worst_roll), 0.01);
}

TEST(DrResampler, RejectsATrackShorterThanOneRow) {
  Track t;
  t.time = {0.0, 1.0};
  t.distance = {0.0, 0.3};
  t.heading = {0.0, 0.0};
  t.roll = {0.0, 0.0};
  EXPECT_THROW(ResampleToDr(t, DrOutputOptions(), "short"), common::DataError);
}

}  // namespace
}  // namespace wheelslam::ins
