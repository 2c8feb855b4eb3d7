// The simulator end to end: determinism, the DR format, ground truth consistent with the DR, and
// the statistics the scenarios are tuned to (roll of the real Seq. 1 file, DR drift of Wheel-INS).
#include "simulation/simulator.h"

#include <cstdio>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "common/angles.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "dr_statistics.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "test_scenarios.h"

namespace wheelslam::simulation {
namespace {

using testing::LoadScenario;

TEST(SimulatorTest, SameSeedSameBytesOtherSeedOtherRun) {
  Scenario sc = LoadScenario("default");
  const SimulationResult a = Simulate(sc);
  const SimulationResult b = Simulate(sc);
  EXPECT_EQ(common::EncodeDrBinary(a.dr), common::EncodeDrBinary(b.dr));
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (size_t i = 0; i < a.truth.size(); ++i) {
    ASSERT_EQ(a.truth[i].north, b.truth[i].north);
    ASSERT_EQ(a.truth[i].bank, b.truth[i].bank);
  }
  sc.seed = 2;
  const SimulationResult c = Simulate(sc);
  EXPECT_NE(common::EncodeDrBinary(a.dr), common::EncodeDrBinary(c.dr));
  // The terrain seed alone fixes the surface: same world, other errors and driving.
  Scenario fixed1 = LoadScenario("default", {"terrain.seed=9"});
  Scenario fixed2 = LoadScenario("default", {"terrain.seed=9", "simulation.seed=5"});
  const SimulationResult f1 = Simulate(fixed1), f2 = Simulate(fixed2);
  EXPECT_NEAR(f1.truth[1000].bank, f2.truth[1000].bank, common::DegToRad(0.3));
  EXPECT_NE(common::EncodeDrBinary(f1.dr), common::EncodeDrBinary(f2.dr));
}

TEST(SimulatorTest, RowsFollowTheDrFormat) {
  const SimulationResult r = Simulate(LoadScenario("default"));
  ASSERT_GT(r.dr.size(), 4000u);
  EXPECT_NO_THROW(common::ValidateDrRows(r.dr, "sim"));
  EXPECT_EQ(r.dr[0].distance, 0.0);
  // Row 0 holds the absolute initial heading (the avenue starts heading about 51 deg).
  EXPECT_NEAR(common::RadToDeg(r.dr[0].heading_increment), 51.0, 2.0);
  for (size_t i = 1; i < r.dr.size(); ++i) {
    ASSERT_EQ(r.dr[i].distance, 0.5) << "rows every 0.5 m of measured distance";
    ASSERT_GE(r.dr[i].time, r.dr[i - 1].time);
    ASSERT_EQ(r.dr[i].time, r.truth[i].time);
  }
  // Measured distance = true distance * (1 + scale error).
  double true_length = 0.0;
  for (const TruthRow& t : r.truth) true_length += t.distance;
  EXPECT_NEAR(0.5 * (r.dr.size() - 1), true_length * (1.0 + r.distance_scale_error), 1e-6);
  EXPECT_EQ(r.truth[0].north, 0.0);
  EXPECT_EQ(r.truth[0].east, 0.0);
}

TEST(SimulatorTest, TrueIncrementsIntegrateToTheTruth) {
  const SimulationResult r = Simulate(LoadScenario("parallel_roads"));
  // The reference DR rule on the true increments (true distance, true heading change).
  double n = 0.0, e = 0.0, h = r.truth[0].heading, worst = 0.0, travelled = 0.0;
  for (size_t i = 1; i < r.truth.size(); ++i) {
    const double dphi = common::WrapAngle(r.truth[i].heading - r.truth[i - 1].heading);
    const double phi = h + dphi / 2.0;
    n += r.truth[i].distance * std::cos(phi);
    e += r.truth[i].distance * std::sin(phi);
    h += dphi;
    travelled += r.truth[i].distance;
    worst = std::max(worst, std::hypot(n - r.truth[i].north, e - r.truth[i].east));
    ASSERT_NEAR(
        r.truth[i].distance,
        std::hypot(r.truth[i].north - r.truth[i - 1].north, r.truth[i].east - r.truth[i - 1].east),
        2e-3);
  }
  // Only the chord-versus-arc error of the midpoint rule remains (mm per U-turn).
  EXPECT_LT(worst, 0.2) << "over " << travelled << " m";
}

TEST(SimulatorTest, WithoutErrorsTheDrIsTheTruth) {
  const SimulationResult r = Simulate(LoadScenario(
      "default",
      {"errors.distance_scale_std=0", "errors.heading_drift_deg_per_100m=0",
       "errors.heading_bias_std_deg_per_100m=0", "errors.angle_random_walk_deg_per_sqrt_h=0",
       "errors.heading_jitter_deg=0", "errors.roll_slow_std_deg=0", "errors.roll_fast_std_deg=0",
       "errors.roll_white_std_deg=0", "errors.roll_lowpass_order=0"}));
  const testing::DeadReckoning dr = testing::Integrate(r.dr);
  double worst = 0.0;
  for (size_t i = 0; i < r.dr.size(); ++i) {
    worst =
        std::max(worst, std::hypot(dr.north[i] - r.truth[i].north, dr.east[i] - r.truth[i].east));
    ASSERT_NEAR(common::WrapAngle(dr.heading[i] - r.truth[i].heading), 0.0, 1e-9);
    ASSERT_EQ(r.dr[i].roll, r.truth[i].bank);
  }
  EXPECT_LT(worst, 0.1);
  // With the default errors the same scenario drifts by metres.
  const SimulationResult noisy = Simulate(LoadScenario("default"));
  const testing::DeadReckoning d2 = testing::Integrate(noisy.dr);
  const size_t last = noisy.dr.size() - 1;
  EXPECT_GT(
      std::hypot(d2.north[last] - noisy.truth[last].north, d2.east[last] - noisy.truth[last].east),
      2.0);
}

// The real file (../shared/data/wheelslam-seq1/wheel-ins_DR.bin, measured with
// evaluation/sim_statistics.py): roll mean -1.58 deg, std 0.63 deg, autocorrelation 0.9 at 8.8 m,
// 0.5 at 37.7 m, 1/e at 52.6 m, lap-to-lap difference std 0.215 deg, heading drift -0.24 deg per
// 100 m. The Seq. 1-like scenario must reproduce them (averaged over three seeds: one 700 m road
// gives one sample of each statistic).
TEST(SimulatorTest, ParallelRoadsRollMatchesTheRealFile) {
  double mean = 0, std = 0, l09 = 0, l05 = 0, l1e = 0, lap = 0, drift = 0;
  const int seeds = 3;
  for (int seed = 1; seed <= seeds; ++seed) {
    const SimulationResult r =
        Simulate(LoadScenario("parallel_roads", {"simulation.seed=" + std::to_string(seed)}));
    const testing::RollStatistics s = testing::ComputeRollStatistics(r.dr);
    const testing::RevisitStatistics v = testing::ComputeRevisitStatistics(r);
    mean += s.mean_deg / seeds;
    std += s.std_deg / seeds;
    l09 += s.lag_09_m / seeds;
    l05 += s.lag_05_m / seeds;
    l1e += s.lag_1e_m / seeds;
    lap += v.lap_diff_std_deg / seeds;
    drift += v.heading_drift_deg_per_100m / seeds;
  }
  EXPECT_NEAR(mean, -1.6, 0.1);
  EXPECT_NEAR(std, 0.63, 0.06);
  EXPECT_NEAR(l09, 9.0, 2.0);
  EXPECT_NEAR(l05, 37.7, 9.0);
  EXPECT_NEAR(l1e, 52.6, 9.0);
  EXPECT_NEAR(lap, 0.215, 0.05);
  EXPECT_GT(drift, -0.45);
  EXPECT_LT(drift, -0.15);
}

// Wheel-INS drifts by less than 1.8 % of the distance travelled: on every scenario the DR error at
// a revisit reaches 1-1.8 % of the distance since the previous visit (95th percentile over all
// revisits, averaged over six seeds: single seeds range from 0.5 % to 2 %).
TEST(SimulatorTest, DrDriftAtRevisitsIsWheelInsLike) {
  for (const char* name : {"default", "parallel_roads", "circuit", "campus", "robot"}) {
    double p95 = 0.0;
    const int seeds = 6;
    for (int seed = 1; seed <= seeds; ++seed) {
      const SimulationResult r =
          Simulate(LoadScenario(name, {"simulation.seed=" + std::to_string(seed)}));
      const testing::RevisitStatistics v = testing::ComputeRevisitStatistics(r);
      ASSERT_GT(v.pairs, 500) << name;
      p95 += v.error_p95_pct / seeds;
    }
    std::printf("%s: revisit error p95 %.2f %% (mean of %d seeds)\n", name, p95, seeds);
    EXPECT_GE(p95, 1.0) << name;
    EXPECT_LE(p95, 1.8) << name;
  }
}

// errors.heading_readout_std_deg: white noise on the heading as written. Against the same seed
// without it, the recorded heading (row 0's absolute heading plus the increments) differs by a
// white sequence of the asked std whose variance does not grow along the run, and nothing else
// in the file or the truth moves.
TEST(SimulatorTest, HeadingReadoutNoiseIsWhiteAndDoesNotAccumulate) {
  const double std_deg = 1.0;
  const SimulationResult clean = Simulate(LoadScenario("parallel_roads"));
  const SimulationResult noisy = Simulate(LoadScenario(
      "parallel_roads", {"errors.heading_readout_std_deg=" + std::to_string(std_deg)}));
  ASSERT_EQ(clean.dr.size(), noisy.dr.size());
  const size_t n = clean.dr.size();
  std::vector<double> w(n);
  double h_clean = 0.0, h_noisy = 0.0;
  for (size_t i = 0; i < n; ++i) {
    ASSERT_EQ(clean.dr[i].time, noisy.dr[i].time);
    ASSERT_EQ(clean.dr[i].distance, noisy.dr[i].distance);
    ASSERT_EQ(clean.dr[i].roll, noisy.dr[i].roll);
    ASSERT_EQ(clean.truth[i].north, noisy.truth[i].north);
    ASSERT_EQ(clean.truth[i].heading, noisy.truth[i].heading);
    h_clean += clean.dr[i].heading_increment;
    h_noisy += noisy.dr[i].heading_increment;
    w[i] = common::RadToDeg(common::WrapAngle(h_noisy - h_clean));
  }
  // Std over each third of the run (about 1.9 km each): the same, and the asked one.
  double third_std[3];
  for (int k = 0; k < 3; ++k) {
    const size_t a = k * n / 3, b = (k + 1) * n / 3;
    double sum = 0.0, sum2 = 0.0;
    for (size_t i = a; i < b; ++i) {
      sum += w[i];
      sum2 += w[i] * w[i];
    }
    const double mean = sum / (b - a);
    third_std[k] = std::sqrt(sum2 / (b - a) - mean * mean);
    EXPECT_NEAR(mean, 0.0, 0.06) << "third " << k;
    EXPECT_NEAR(third_std[k], std_deg, 0.05 * std_deg) << "third " << k;
  }
  EXPECT_NEAR(third_std[2] / third_std[0], 1.0, 0.08) << "the read-out error must not grow";
  // White: consecutive rows uncorrelated (3800 rows per third: 3 sigma of r is 0.03).
  double lag1 = 0.0, var = 0.0;
  for (size_t i = 1; i < n; ++i) lag1 += w[i] * w[i - 1];
  for (size_t i = 0; i < n; ++i) var += w[i] * w[i];
  EXPECT_NEAR(lag1 / var, 0.0, 0.04);
}

// plan.lap_offset_m: every lap is driven on its own line, one offset for all its legs, uniform
// in +-lap_offset_m / 2. Against the same seed without it, the lateral position in the middle of
// each leg (past the blend) moves by the lap's offset.
TEST(SimulatorTest, LapOffsetShiftsEachLapByOneDrawWithinTheAskedSpread) {
  const double spread_m = 1.0;
  const int laps = 60;
  const Scenario clean = LoadScenario("default", {"plan.laps=" + std::to_string(laps)});
  const Scenario shifted = LoadScenario(
      "default", {"plan.laps=" + std::to_string(laps), "plan.lap_offset_m=" + std::to_string(spread_m)});
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& road : clean.roads) roads.emplace_back(road);
  const Route a = BuildRoute(clean, roads, clean.seed);
  const Route b = BuildRoute(shifted, roads, shifted.seed);
  // The lateral position at the middle sample of every leg piece, in driving order.
  auto middles = [](const Route& route) {
    std::vector<std::pair<int, double>> out;  // (lap, lateral)
    std::vector<int> first(route.pieces.size(), -1), count(route.pieces.size(), 0);
    for (size_t i = 0; i < route.samples.size(); ++i) {
      const int p = route.samples[i].piece;
      if (first[p] < 0) first[p] = static_cast<int>(i);
      ++count[p];
    }
    for (size_t p = 0; p < route.pieces.size(); ++p) {
      if (route.pieces[p].connector || count[p] < 100) continue;
      out.emplace_back(route.pieces[p].lap, route.samples[first[p] + count[p] / 2].lateral);
    }
    return out;
  };
  const auto ma = middles(a), mb = middles(b);
  ASSERT_EQ(ma.size(), mb.size());
  ASSERT_EQ(ma.size(), 2u * laps);  // two legs per lap
  std::vector<double> per_lap(laps, std::numeric_limits<double>::quiet_NaN());
  for (size_t k = 0; k < ma.size(); ++k) {
    ASSERT_EQ(ma[k].first, mb[k].first);
    const double shift = mb[k].second - ma[k].second;
    double& lap_shift = per_lap[ma[k].first];
    if (std::isnan(lap_shift)) lap_shift = shift;
    EXPECT_NEAR(shift, lap_shift, 1e-9) << "one offset for all legs of lap " << ma[k].first;
    EXPECT_LE(std::abs(shift), 0.5 * spread_m + 1e-9);
  }
  double lo = 1e9, hi = -1e9, sum = 0.0, sum2 = 0.0;
  for (double v : per_lap) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    sum += v;
    sum2 += v * v;
  }
  // Uniform on +-0.5 m: std 1/sqrt(12) = 0.289 m; 60 draws span nearly all of it.
  const double std_m = std::sqrt(sum2 / laps - (sum / laps) * (sum / laps));
  EXPECT_GT(hi - lo, 0.85 * spread_m);
  EXPECT_NEAR(std_m, spread_m / std::sqrt(12.0), 0.06);
}

TEST(SimulatorTest, InvalidScenariosThrowConfigErrorsNamingTheKey) {
  Scenario sc = LoadScenario("default");
  sc.vehicle.speed_mps = -1.0;
  try {
    Simulate(sc);
    FAIL();
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle.speed_mps"), std::string::npos) << e.what();
  }
  sc = LoadScenario("default");
  sc.errors.roll_lowpass_order = 3;
  EXPECT_THROW(Simulate(sc), common::ConfigError);
  sc = LoadScenario("default");
  sc.plan.legs[0].road = "nowhere";
  try {
    Simulate(sc);
    FAIL();
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("plan.legs[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("nowhere"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wheelslam::simulation
