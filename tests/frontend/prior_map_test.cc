// The filter in a prior map (ParticleFilter::SetPriorMap, StartOptions): a drive that never meets
// the map is the plain run; a drive on the map's road closes against it from its first full
// sequence and stays nearer the truth than alone, also from a start 10 m and 10 deg off.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "common/angles.h"
#include "common/dead_reckoning.h"
#include "common/random.h"
#include "frontend/particle_filter.h"

namespace wheelslam::frontend {
namespace {

// A square circuit of 240 m (four straights, four 90 deg turns) whose bank profile is fixed by
// `world`; a drive of it with its own DR errors (`drive`: heading noise, a heading drift and the
// roll's read-out noise) starting `start_row` rows into the lap. `truth` receives the true pose
// of every row (the error-free DR).
struct Drive {
  std::vector<common::DrRow> rows;
  std::vector<common::Pose2> truth;
};

Drive CircuitDrive(uint64_t world, uint64_t drive, int laps, int start_row = 0) {
  constexpr double kStep = 0.5;
  constexpr int kPerLap = 480;
  std::vector<double> curvature(kPerLap, 0.0), bank(kPerLap);
  const int turn = kPerLap / 16;
  for (int q = 0; q < 4; ++q) {
    for (int j = 0; j < turn; ++j) curvature[q * kPerLap / 4 + j] = (M_PI / 2) / turn;
  }
  // A bank of many wavelengths (4-60 m, random phases): it matches at one place only, as real
  // roads do.
  common::Rng world_rng(world);
  std::vector<double> wavelength(16), phase(16);
  for (int k = 0; k < 16; ++k) {
    wavelength[k] = 4.0 + 56.0 * world_rng.Uniform();
    phase[k] = 6.28 * world_rng.Uniform();
  }
  for (int j = 0; j < kPerLap; ++j) {
    const double s = j * kStep;
    bank[j] = -0.028;
    for (int k = 0; k < 16; ++k) bank[j] += 0.0025 * std::sin(6.28 * s / wavelength[k] + phase[k]);
  }
  // The true pose at start_row of the lap (the lap starts at the origin heading 0.3 rad): every
  // drive's truth is in one frame.
  common::Pose2 truth{0.0, 0.0, 0.3};
  for (int j = 1; j <= start_row; ++j) common::DeadReckoningStep(kStep, curvature[j], &truth);
  const double heading = truth.heading;
  common::Rng rng(drive);
  const double drift = 0.0002 * (rng.Uniform() - 0.5);
  Drive d;
  double t = 1000.0;
  d.rows.push_back({t, 0.0, heading, bank[start_row % kPerLap]});
  d.truth.push_back(truth);
  for (int n = 1; n < laps * kPerLap; ++n) {
    const int j = (start_row + n) % kPerLap;
    t += 0.08 + 0.01 * rng.Uniform();
    common::DeadReckoningStep(kStep, curvature[j], &truth);
    d.truth.push_back(truth);
    d.rows.push_back({t, kStep, curvature[j] + drift + 0.0003 * rng.Normal(),
                      bank[j] + 0.0005 * rng.Normal()});
  }
  return d;
}

// The map of a drive: its rolls along its true poses, moved by `shift_east` metres.
PriorMap MapOf(const Drive& d, double shift_east = 0.0) {
  PriorMap map;
  PriorDrive& drive = map.drives.emplace_back();
  for (size_t i = 0; i < d.rows.size(); ++i) {
    drive.rolls.push_back(d.rows[i].roll);
    drive.poses.push_back({d.truth[i].north, d.truth[i].east + shift_east, d.truth[i].heading});
  }
  return map;
}

struct DriveRun {
  std::vector<common::Pose2> filter;
  std::vector<common::LoopClosure> closures;  ///< rows counted from the drive's row 0
  std::vector<common::Pose2> best;
  int first_row = 0;
};

DriveRun RunDrive(const Drive& d, FrontendOptions o, const PriorMap* map) {
  o.initial_heading = d.rows[0].heading_increment;
  ParticleFilter filter(o);
  if (map != nullptr) filter.SetPriorMap(*map);
  DriveRun run;
  run.first_row = filter.first_row();
  for (const common::DrRow& row : d.rows) {
    filter.Step(row);
    run.filter.push_back(filter.WeightedMean());
  }
  const int best = filter.BestParticle();
  run.closures = filter.LineageClosures(best);
  for (common::LoopClosure& c : run.closures) c.row -= run.first_row;
  run.best = filter.ReplayLineage(best).poses;
  return run;
}

double Rmse(const std::vector<common::Pose2>& a, const std::vector<common::Pose2>& truth,
            size_t begin = 0) {
  double sum = 0.0;
  for (size_t i = begin; i < truth.size(); ++i) {
    sum += std::pow(a[i].north - truth[i].north, 2) + std::pow(a[i].east - truth[i].east, 2);
  }
  return std::sqrt(sum / (truth.size() - begin));
}

TEST(PriorMapTest, AMapTheDriveNeverMeetsLeavesThePlainRunBitForBit) {
  const Drive map_drive = CircuitDrive(1, 11, 1);
  const Drive drive = CircuitDrive(1, 12, 2);
  const PriorMap far = MapOf(map_drive, 5000.0);
  FrontendOptions o;
  const DriveRun plain = RunDrive(drive, o, nullptr);
  const DriveRun with_map = RunDrive(drive, o, &far);
  EXPECT_EQ(with_map.first_row, static_cast<int>(map_drive.rows.size()));
  ASSERT_EQ(plain.filter.size(), with_map.filter.size());
  for (size_t i = 0; i < plain.filter.size(); ++i) {
    ASSERT_EQ(plain.filter[i].north, with_map.filter[i].north) << "row " << i;
    ASSERT_EQ(plain.filter[i].east, with_map.filter[i].east) << "row " << i;
    ASSERT_EQ(plain.filter[i].heading, with_map.filter[i].heading) << "row " << i;
  }
  ASSERT_EQ(plain.closures.size(), with_map.closures.size());
  ASSERT_GT(plain.closures.size(), 0u);  // its own second lap closes
  for (size_t j = 0; j < plain.closures.size(); ++j) {
    EXPECT_EQ(plain.closures[j].row, with_map.closures[j].row);
    EXPECT_EQ(plain.closures[j].matched_row + with_map.first_row,
              with_map.closures[j].matched_row);
  }
  ASSERT_EQ(plain.best.size(), with_map.best.size());
  for (size_t i = 0; i < plain.best.size(); ++i) ASSERT_EQ(plain.best[i].north, with_map.best[i].north);
}

TEST(PriorMapTest, ADriveOnTheMapsRoadClosesAgainstItFromItsFirstFullSequence) {
  const Drive map_drive = CircuitDrive(2, 21, 1);
  const Drive drive = CircuitDrive(2, 22, 1, /*start_row=*/130);  // starts on another leg
  const PriorMap map = MapOf(map_drive);
  FrontendOptions o;
  o.start.north_m = drive.truth[0].north;  // the drive's start in the map's frame
  o.start.east_m = drive.truth[0].east;
  const DriveRun alone = RunDrive(drive, o, nullptr);
  const DriveRun in_map = RunDrive(drive, o, &map);
  // Alone, one lap has nothing to close against; in the map the first closures come as soon
  // as the drive has a full sequence (100 rows) and the window its count (5 evaluations).
  EXPECT_TRUE(alone.closures.empty());
  ASSERT_FALSE(in_map.closures.empty());
  EXPECT_LT(in_map.closures.front().row, 100 + 5 * 3 + 10);
  for (const common::LoopClosure& c : in_map.closures) {
    EXPECT_LT(c.matched_row, in_map.first_row) << "row " << c.row;  // against the map
  }
  const double rmse_alone = Rmse(alone.filter, drive.truth);
  const double rmse_in_map = Rmse(in_map.filter, drive.truth);
  EXPECT_LT(rmse_in_map, 0.5 * rmse_alone) << rmse_in_map << " m against " << rmse_alone << " m";
}

TEST(PriorMapTest, AStartTenMetresAndTenDegreesOffStillLocksOn) {
  const Drive map_drive = CircuitDrive(3, 31, 1);
  const Drive drive = CircuitDrive(3, 32, 1, /*start_row=*/200);
  const PriorMap map = MapOf(map_drive);
  FrontendOptions o;
  // 10 m off, the stds 10 m and 10 deg.
  o.start = {drive.truth[0].north + 7.07, drive.truth[0].east - 7.07, 10.0, 10.0,
             common::DegToRad(10.0)};
  Drive off = drive;
  off.rows[0].heading_increment += common::DegToRad(10.0);  // the start heading 10 deg off
  const DriveRun in_map = RunDrive(off, o, &map);
  FrontendOptions plain_options;
  plain_options.start.north_m = drive.truth[0].north;
  plain_options.start.east_m = drive.truth[0].east;
  const DriveRun alone = RunDrive(drive, plain_options, nullptr);  // from the true start
  ASSERT_FALSE(in_map.closures.empty());
  // Locked on at the first full sequence (the start 10 m off until then): within 0.5 m of the
  // truth at row 120, and from there on nearer the truth than the drive alone that started at
  // the true pose (measured: 1.01 m RMS against 1.33 m).
  const double at_lock = std::hypot(in_map.filter[120].north - drive.truth[120].north,
                                    in_map.filter[120].east - drive.truth[120].east);
  EXPECT_LT(at_lock, 0.5) << at_lock << " m";
  const double rmse_in_map = Rmse(in_map.filter, drive.truth, 120);
  const double rmse_alone = Rmse(alone.filter, drive.truth, 120);
  EXPECT_LT(rmse_in_map, rmse_alone) << rmse_in_map << " m against " << rmse_alone << " m";
}

TEST(PriorMapTest, TheMapComesBeforeTheFirstRowAndItsDrivesMatchTheirPoses) {
  FrontendOptions o;
  ParticleFilter filter(o);
  PriorMap bad;
  bad.drives.push_back({{0.0, 0.0}, {common::Pose2{}}});
  EXPECT_THROW(filter.SetPriorMap(bad), std::invalid_argument);
  filter.Step({0.0, 0.0, 0.0, 0.0});
  EXPECT_THROW(filter.SetPriorMap(PriorMap{}), std::logic_error);
}

}  // namespace
}  // namespace wheelslam::frontend
