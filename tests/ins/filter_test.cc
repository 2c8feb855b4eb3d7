// The EKF on a simulated drive with the default sensor noise: consistent (the normalised
// estimation error squared of the horizontal position stays within chi-square bounds on average)
// and far better than the simulator's own Wheel-INS error model; and deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <Eigen/Dense>

#include "common/angles.h"
#include "common/random.h"
#include "common/trajectory_io.h"
#include "ins/wheel_ins.h"
#include "sim_helpers.h"

namespace wheelslam::ins {
namespace {

struct Nees {
  double mean = 0.0;
  double max_error_m = 0.0;
  double distance_m = 0.0;
};

Nees RunAndScore(uint64_t seed, double speed_std) {
  simulation::Scenario sc =
      testing::LoadScenario("default", {"plan.laps=1", "simulation.seed=" + std::to_string(seed)});
  const simulation::ImuSynthesisOptions imu;  // default noise
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  options.update.speed_std_mps = options.update.nhc_std_mps = speed_std;
  const InsResult result = RunWheelIns(testing::AsData(sim), options);
  // Truth at every IMU sample (truth_every = 1): index by time.
  const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
  Nees out;
  double sum = 0.0;
  int count = 0;
  for (const NavRecord& r : result.navigation) {
    const long k = std::lround((r.time - t0) / T);
    if (k < 0 || k >= static_cast<long>(sim.truth.size())) continue;
    const simulation::ImuTruth& t = sim.truth[k];
    EXPECT_NEAR(t.time, r.time, 1e-6);
    const Eigen::Vector2d e(r.p.x() - t.north, r.p.y() - t.east);
    out.max_error_m = std::max(out.max_error_m, e.norm());
    if (r.time - t0 < 20.0) continue;  // the static start: errors of millimetres
    sum += e.dot(r.p_cov_ne.ldlt().solve(e));
    ++count;
  }
  out.mean = sum / count;
  out.distance_m = sim.truth.back().distance;
  return out;
}

TEST(WheelInsFilter, PositionNeesIsConsistentOnSimulatedDrives) {
  // One lap of the default scenario (700 m, 2 min) on 12 seeds. With 2 degrees of freedom a
  // consistent filter has E[NEES] = 2; one run's errors are strongly correlated in time (mostly
  // one heading error growing with distance), so the mean over seeds and times is what is
  // bounded. The wheel-speed / NHC noise is what the simulated wheel has (no slip, exact radius:
  // the speed's error is the gyro's, about 1e-4 m/s; 0.002 m/s here): with the 0.05 m/s of real
  // wheels the smaller axis of the covariance is that noise, absent from the errors, and the
  // NEES cannot pass 1. Measured (ins/README.md, "EKF consistency"): 0.94 before the filter
  // started with the alignment's gyro-bias uncertainty and no position uncertainty, 1.40 after
  // (48 seeds: 0.87 -> 1.25), 1.90 once it also started at the end of the static samples
  // instead of propagating through them again (48 seeds: 1.65; 1.97 at 0.0001 m/s).
  double sum = 0.0;
  int runs = 0;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const Nees n = RunAndScore(seed, 0.002);
    SCOPED_TRACE("seed " + std::to_string(seed));
    EXPECT_LT(n.mean, 8.0);
    EXPECT_LT(n.max_error_m / n.distance_m, 0.003);  // drift <= 0.3 %
    sum += n.mean;
    ++runs;
  }
  const double mean = sum / runs;
  RecordProperty("mean_nees", std::to_string(mean));
  EXPECT_GT(mean, 1.6);
  EXPECT_LT(mean, 4.0);
}

// The filter starts from what the alignment knows: the position is the origin by definition (no
// uncertainty), and the gyro bias is the static start's mean rate, whose uncertainty is the bias
// instability combined with ARW / sqrt(static duration) (10 s of 0.24 deg/sqrt(h) leave 4.6
// deg/h of the prior 10 deg/h). With the prior alone and 1 cm of initial position std, both stds
// were pessimistic (NEES 0.94 above).
TEST(WheelInsFilter, StartsWithTheAlignmentsUncertainty) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  const simulation::ImuSynthesisOptions imu;  // default noise
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 10);
  const InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const InsResult result = RunWheelIns(testing::AsData(sim), options);
  const double sb = options.imu.gyro_bias_std, arw = options.imu.gyro_arw;
  const double T = result.summary.alignment.duration_s;
  EXPECT_GT(T, 8.0);
  const double expected = sb * arw / std::sqrt(arw * arw + sb * sb * T);
  EXPECT_NEAR(result.summary.alignment.gyro_bias_std_radps, expected, 1e-12);
  EXPECT_LT(common::RadToDeg(expected) * 3600.0, 5.0);  // deg/h, against the prior 10
  EXPECT_EQ(result.navigation.front().p_cov_ne.norm(), 0.0);
  // The aligned state describes the end of the static samples, so the filter starts there: the
  // static samples, already used by the alignment, add no heading uncertainty (re-propagating
  // them added 2 ARW^2 T, 0.018 deg after these 10 s, where the true heading error is zero).
  const size_t end = result.summary.alignment.static_samples;
  ASSERT_GT(end, 100u);
  const NavRecord* last_static = nullptr;
  for (const NavRecord& r : result.navigation) {
    if (r.time <= sim.samples[end - 1].time + 1e-9) last_static = &r;
  }
  ASSERT_NE(last_static, nullptr);
  EXPECT_GT(last_static->time - sim.samples.front().time, 8.0);
  EXPECT_NEAR(last_static->heading_std, options.alignment.heading_std_rad, 1e-15);
  EXPECT_EQ(last_static->p_cov_ne.norm(), 0.0);
}

// The measurement behind the README's "EKF consistency" figures, not run by default:
//   NEES_SEEDS=48 NEES_SPEED=0.002 build/tests/ins/ins_test --gtest_also_run_disabled_tests \
//     --gtest_filter='*NeesByAxis*'
// The horizontal NEES split along the eigenvectors of the position covariance (each axis
// averages 1 when consistent) and the heading's NEES, per seed and in the mean.
TEST(WheelInsFilter, DISABLED_NeesByAxis) {
  const auto env = [](const char* name, double fallback) {
    const char* v = std::getenv(name);
    return v != nullptr ? std::atof(v) : fallback;
  };
  const int seeds = static_cast<int>(env("NEES_SEEDS", 12));
  const double speed_std = env("NEES_SPEED", 0.002);
  double all = 0.0, minor = 0.0, major = 0.0, heading = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    simulation::Scenario sc = testing::LoadScenario(
        "default", {"plan.laps=1", "simulation.seed=" + std::to_string(seed)});
    simulation::ImuSynthesisOptions imu;
    if (const char* only = std::getenv("NEES_ONLY")) {  // e.g. "gyro_scale,accel_bias"
      const std::string list = only;
      const simulation::ImuSynthesisOptions full;
      imu = testing::CleanImu();
      const auto has = [&list](const char* k) { return list.find(k) != std::string::npos; };
      if (has("gyro_scale")) imu.gyro_scale_ppm = full.gyro_scale_ppm;
      if (has("accel_scale")) imu.accel_scale_ppm = full.accel_scale_ppm;
      if (has("gyro_bias")) imu.gyro_bias_deg_per_h = full.gyro_bias_deg_per_h;
      if (has("accel_bias")) imu.accel_bias_mgal = full.accel_bias_mgal;
      if (has("arw")) imu.gyro_arw_deg_per_sqrt_h = full.gyro_arw_deg_per_sqrt_h;
      if (has("vrw")) imu.accel_vrw_mps_per_sqrt_h = full.accel_vrw_mps_per_sqrt_h;
    }
    const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
    InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
    options.update.speed_std_mps = options.update.nhc_std_mps = speed_std;
    if (env("NEES_TAU_H", 0) > 0) options.imu.correlation_time_s = env("NEES_TAU_H", 0) * 3600.0;
    const InsResult result = RunWheelIns(testing::AsData(sim), options);
    const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
    double a = 0.0, b = 0.0, c = 0.0, h = 0.0;
    int n = 0;
    for (const NavRecord& r : result.navigation) {
      const long k = std::lround((r.time - t0) / T);
      if (k < 0 || k >= static_cast<long>(sim.truth.size()) || r.time - t0 < 20.0) continue;
      const simulation::ImuTruth& t = sim.truth[k];
      const Eigen::Vector2d e(r.p.x() - t.north, r.p.y() - t.east);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(r.p_cov_ne);
      a += std::pow(es.eigenvectors().col(0).dot(e), 2) / es.eigenvalues()[0];
      b += std::pow(es.eigenvectors().col(1).dot(e), 2) / es.eigenvalues()[1];
      c += e.dot(r.p_cov_ne.ldlt().solve(e));
      h += std::pow(common::WrapAngle(r.heading - t.heading) / r.heading_std, 2);
      ++n;
    }
    std::printf("seed %2d: NEES %.3f (minor axis %.3f, major %.3f), heading %.3f\n", seed, c / n,
                a / n, b / n, h / n);
    if (env("NEES_VERBOSE", 0) != 0) {
      common::Rng scale_rng(common::HashCombine(sc.seed, 44));
      Eigen::Vector3d sg;
      for (int i = 0; i < 3; ++i) {
        sg[i] = imu.gyro_scale_ppm * scale_rng.Normal();
        scale_rng.Normal();
      }
      const NavRecord& last = result.navigation.back();
      const simulation::ImuTruth& tl = sim.truth[std::lround((last.time - t0) / T)];
      std::printf("  final heading err %.4f std %.4f deg; sg true %.0f %.0f %.0f est %.0f %.0f %.0f ppm\n",
                  common::RadToDeg(common::WrapAngle(last.heading - tl.heading)),
                  common::RadToDeg(last.heading_std), sg.x(), sg.y(), sg.z(),
                  1e6 * result.summary.final_state.gyro_scale.x(),
                  1e6 * result.summary.final_state.gyro_scale.y(),
                  1e6 * result.summary.final_state.gyro_scale.z());
    }
    all += c / n;
    minor += a / n;
    major += b / n;
    heading += h / n;
  }
  std::printf("mean of %d seeds: NEES %.3f (minor axis %.3f, major %.3f), heading %.3f\n", seeds,
              all / seeds, minor / seeds, major / seeds, heading / seeds);
}

// The wheel speed enters without lag: while the vehicle speeds up and slows down at up to
// 1-1.5 m/s^2 (the default scenario's limits), the filter's speed follows the true speed to
// millimetres per second; a 0.1 s trailing mean (50 ms late) would be 50-75 mm/s off.
TEST(WheelInsFilter, WheelSpeedHasNoLag) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  const simulation::ImuSynthesisOptions imu = testing::CleanImu();
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  const InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const InsResult result = RunWheelIns(testing::AsData(sim), options);
  const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
  double worst = 0.0, worst_accel = 0.0;
  for (const NavRecord& r : result.navigation) {
    const long k = std::lround((r.time - t0) / T);
    if (k < 10 || k + 10 >= static_cast<long>(sim.truth.size())) continue;
    const double accel = (sim.truth[k + 10].speed - sim.truth[k - 10].speed) / (20 * T);
    worst_accel = std::max(worst_accel, std::abs(accel));
    worst = std::max(worst, std::abs(std::hypot(r.v.x(), r.v.y()) - sim.truth[k].speed));
  }
  RecordProperty("worst_speed_error_mps", std::to_string(worst));
  RecordProperty("worst_accel_mps2", std::to_string(worst_accel));
  EXPECT_GT(worst_accel, 0.9);  // the drive does accelerate
  EXPECT_LT(worst, 0.01);
  // And the speed is the wheel's spin relative to the vehicle: on banked turns the yaw rate has a
  // component sin(bank) x yaw rate along the tilted axle, which taken as spin put the worst
  // speed error at 2.2 mm/s here (0.8 mm/s without it).
  EXPECT_LT(worst, 0.0015);
}


// A sensor tilted on the wheel (its z axis 1.4 deg off the axle, as IMU1 of the WID trials):
// the gyro's x axis reads 2.4 % of the spin, constant. Told the axle is exactly +z, the filter
// takes the coning z axis for the axle, its vehicle frame wobbles by 1.4 deg at the wheel rate
// and the NHC fights it (one clean lap drifts 1.08 %); given the measured direction (a list in
// mounting.axle_axis) it is as good as an untilted sensor. On WID trial 02 IMU1 this took the
// SE(2) final error from 1.64 % to 0.93 % (ins/README.md).
TEST(WheelInsFilter, TiltedSensorNeedsItsMeasuredAxle) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  simulation::ImuSynthesisOptions imu = testing::CleanImu();
  imu.axle_axis = Eigen::Vector3d(0.024, -0.0025, 1.0).normalized();
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  const auto drift = [&](const InsOptions& options) {
    const InsResult result = RunWheelIns(testing::AsData(sim), options);
    const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
    double worst = 0.0;
    for (const NavRecord& r : result.navigation) {
      const long k = std::lround((r.time - t0) / T);
      if (k < 0 || k >= static_cast<long>(sim.truth.size())) continue;
      worst = std::max(worst, std::hypot(r.p.x() - sim.truth[k].north, r.p.y() - sim.truth[k].east));
    }
    return worst / sim.truth.back().distance;
  };
  const InsOptions measured = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  ASSERT_LT((measured.mounting.axle_axis - imu.axle_axis).norm(), 1e-12);  // written as a list
  InsOptions nominal = measured;
  nominal.mounting.axle_axis = Eigen::Vector3d::UnitZ();
  const double d_measured = drift(measured), d_nominal = drift(nominal);
  RecordProperty("drift_measured_axle_percent", std::to_string(100.0 * d_measured));
  RecordProperty("drift_nominal_axle_percent", std::to_string(100.0 * d_nominal));
  // Measured: 0.0013 % with the measured axle, 1.08 % with +z (clean sensor, one lap).
  EXPECT_LT(d_measured, 0.0002);
  EXPECT_GT(d_nominal, 0.005);
}

// Without a heading source the vehicle heading is not observable (no Earth rate here, the wheel
// speed and the NHC are blind to a rotation about the vertical): the filter's heading std must
// not shrink. The error dynamics once used the attitude at the start of each sample interval,
// which for a spinning wheel adds a steady spurious g omega dt / 2 along the vehicle's x axis
// (0.35 m/s^2 on the robot); through it a 5 deg initial heading std fell to 0.02 deg in 90 s
// and the heading "estimate" jumped by 44 deg.
TEST(WheelInsFilter, HeadingIsNotObservedWithoutAHeadingSource) {
  for (const char* name : {"default", "robot"}) {
    SCOPED_TRACE(name);
    simulation::Scenario sc = testing::LoadScenario(name, {"plan.laps=1"});
    const simulation::ImuSynthesisOptions imu = testing::CleanImu();
    const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
    InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
    options.alignment.heading_std_rad = common::DegToRad(5.0);
    const InsResult result = RunWheelIns(testing::AsData(sim), options);
    const NavRecord& last = result.navigation.back();
    RecordProperty(std::string(name) + "_final_heading_std_deg",
                   std::to_string(common::RadToDeg(last.heading_std)));
    EXPECT_GT(common::RadToDeg(last.heading_std), 4.5);
    const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
    double worst = 0.0;
    for (const NavRecord& r : result.navigation) {
      const long k = std::lround((r.time - t0) / T);
      if (k < 0 || k >= static_cast<long>(sim.truth.size())) continue;
      worst = std::max(worst, std::abs(common::WrapAngle(r.heading - sim.truth[k].heading)));
    }
    EXPECT_LT(common::RadToDeg(worst), 0.3);  // the true initial heading is kept
  }
}

// The robot (wheel radius 0.097 m, 1.4 m/s, 0.6 m U-turns on 1 deg crowned paths, the loops
// turning the same way: 3420 deg net over 5 laps) with the default IMU errors, seed 1: drift
// <= 0.3 % (issue 11), and the heading error within 3 sigma of the filter's own heading std.
// Before the two fixes this run drifted 0.52 % with a heading error of 8.7 deg against a std of
// 0.6 deg: the yaw-gyro scale factors were estimated 2500 ppm off.
TEST(WheelInsFilter, RobotLoopsWithDefaultNoiseStayWithinDriftAndSigma) {
  simulation::Scenario sc = testing::LoadScenario("robot", {"simulation.seed=1"});
  const simulation::ImuSynthesisOptions imu;
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  const InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const InsResult result = RunWheelIns(testing::AsData(sim), options);
  const double t0 = sim.truth.front().time, T = 1.0 / imu.rate_hz;
  double max_error = 0.0, worst_sigma = 0.0;
  for (const NavRecord& r : result.navigation) {
    const long k = std::lround((r.time - t0) / T);
    if (k < 0 || k >= static_cast<long>(sim.truth.size())) continue;
    const simulation::ImuTruth& t = sim.truth[k];
    max_error = std::max(max_error, std::hypot(r.p.x() - t.north, r.p.y() - t.east));
    const double e = std::abs(common::WrapAngle(r.heading - t.heading));
    worst_sigma = std::max(worst_sigma, e / std::max(r.heading_std, 1e-6));
  }
  const double drift = max_error / sim.truth.back().distance;
  RecordProperty("drift_percent", std::to_string(100.0 * drift));
  RecordProperty("worst_heading_error_sigmas", std::to_string(worst_sigma));
  EXPECT_LT(drift, 0.003);
  EXPECT_LT(worst_sigma, 3.0);
}

// initial_heading_deg: auto from a position track (here the simulator's wheel-centre truth):
// the start is turned by the difference between the track's chord and the filter's own chord
// of the same length, so the heading comes out right even where the first metres curve (a chord
// alone is off by the heading change along it). Robot: the first 20 m include the junction.
TEST(WheelInsFilter, AutoHeadingFromATrackMatchesTheTruth) {
  for (const char* name : {"default", "robot", "campus"}) {
    SCOPED_TRACE(name);
    simulation::Scenario sc = testing::LoadScenario(name, {"plan.laps=1"});
    const simulation::ImuSynthesisOptions imu;  // default noise
    const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 20);
    const std::string path = ::testing::TempDir() + "/wheelslam_track_" + name + ".csv";
    {
      std::ofstream out(path);
      out << "time,north,east\n";
      // Turned by 40 deg about the start, so that heading 0 (the config's) cannot pass.
      const double c = std::cos(common::DegToRad(40.0)), s = std::sin(common::DegToRad(40.0));
      for (const simulation::ImuTruth& t : sim.truth) {
        const double n = t.north - sim.truth.front().north, e = t.east - sim.truth.front().east;
        out << common::Format("%.3f,%.4f,%.4f\n", t.time, c * n - s * e, s * n + c * e);
      }
    }
    InsOptions options = testing::OptionsFor(sc, imu, 0.0);
    options.alignment.initial_heading_auto = true;
    options.alignment.heading_track.file = path;
    options.alignment.heading_track.max_deviation_m = 100.0;  // the robot's start turns
    const InsResult result = RunWheelIns(testing::AsData(sim), options);
    std::remove(path.c_str());
    const double err = common::WrapAngle(result.navigation.front().heading -
                                         sim.truth.front().heading - common::DegToRad(40.0));
    RecordProperty(std::string(name) + "_initial_heading_error_deg",
                   std::to_string(common::RadToDeg(err)));
    EXPECT_LT(std::abs(common::RadToDeg(err)), 0.1);
    EXPECT_EQ(result.summary.alignment.heading_source, "heading_track " + path);
  }
}
}  // namespace
}  // namespace wheelslam::ins
