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
  // NEES cannot pass 1. Measured (docs/experiments/ins-nees-consistency.md): 0.94 before the filter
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

// Max horizontal error over the run / distance driven, against the simulator's truth.
double MaxDrift(const InsResult& result, const simulation::ImuSynthesisResult& sim, double rate) {
  const double t0 = sim.truth.front().time, T = 1.0 / rate;
  double worst = 0.0;
  for (const NavRecord& r : result.navigation) {
    const long k = std::lround((r.time - t0) / T);
    if (k < 0 || k >= static_cast<long>(sim.truth.size())) continue;
    worst = std::max(worst, std::hypot(r.p.x() - sim.truth[k].north, r.p.y() - sim.truth[k].east));
  }
  return worst / sim.truth.back().distance;
}

// A sensor tilted on the wheel (its z axis 1.4 deg off the axle, as IMU1 of the WID trials):
// the gyro's x axis reads 2.4 % of the spin, constant. Told the axle is exactly +z, the filter
// takes the coning z axis for the axle, its vehicle frame wobbles by 1.4 deg at the wheel rate
// and the NHC fights it (one clean lap drifts 1.08 %); given the measured direction (a list in
// mounting.axle_axis) it is as good as an untilted sensor. On WID trial 02 IMU1 this took the
// SE(2) final error from 1.64 % to 0.93 % (docs/experiments/ins-wid-trials.md).
TEST(WheelInsFilter, TiltedSensorNeedsItsMeasuredAxle) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  simulation::ImuSynthesisOptions imu = testing::CleanImu();
  imu.axle_axis = Eigen::Vector3d(0.024, -0.0025, 1.0).normalized();
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  const auto drift = [&](const InsOptions& options) {
    return MaxDrift(RunWheelIns(testing::AsData(sim), options), sim, imu.rate_hz);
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

// The wheel-radius scale state (mounting.wheel_radius_scale_std): the filter is told a radius
// 1.5 % too large (the nominal radius of the WID trials is 1.3-1.7 % too large on two of them).
// The axle gyro's scale factor cannot take the error up: it also turns the wheel angle the INS
// integrates, which gravity in the rotating accelerometers shows; the radius scale is seen
// where the speed changes (the INS's velocity change against r (1 + k) spin). Default scenario,
// one lap (700 m), the default IMU errors, seed 1. Measured: without the state 0.73 % drift;
// with it k = -1.53 +- 0.26 % (true -1.478 %), within 0.3 % of the truth from 9 m on, and
// 0.10 % drift (docs/experiments/ins-wheel-radius-scale.md).
TEST(WheelInsFilter, RadiusScaleStateRecoversAWrongRadius) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  const simulation::ImuSynthesisOptions imu;  // default noise
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const double r_true = options.mounting.wheel_radius_m;
  options.mounting.wheel_radius_m = 1.015 * r_true;
  const double k_true = r_true / options.mounting.wheel_radius_m - 1.0;  // -1.478 %
  const InsResult off = RunWheelIns(testing::AsData(sim), options);
  options.mounting.wheel_radius_scale_std = 0.02;
  const InsResult on = RunWheelIns(testing::AsData(sim), options);
  const double k = on.summary.wheel_radius_scale, k_std = on.summary.wheel_radius_scale_std;
  const double d_off = MaxDrift(off, sim, imu.rate_hz), d_on = MaxDrift(on, sim, imu.rate_hz);
  // How far it takes: the first record within 0.3 % of the truth and staying there.
  double settled_m = 0.0;
  for (const NavRecord& r : on.navigation) {
    if (std::abs(r.wheel_radius_scale - k_true) > 0.003) settled_m = r.distance;
  }
  RecordProperty("radius_scale_percent", std::to_string(100.0 * k));
  RecordProperty("radius_scale_std_percent", std::to_string(100.0 * k_std));
  RecordProperty("settled_within_0.3_percent_after_m", std::to_string(settled_m));
  RecordProperty("drift_without_percent", std::to_string(100.0 * d_off));
  RecordProperty("drift_with_percent", std::to_string(100.0 * d_on));
  EXPECT_EQ(off.summary.wheel_radius_scale, 0.0);
  EXPECT_EQ(off.summary.wheel_radius_scale_std, 0.0);
  EXPECT_LT(std::abs(k - k_true), 3.0 * k_std);
  EXPECT_LT(std::abs(k - k_true), 0.003);
  EXPECT_LT(k_std, 0.005);  // from the 2 % prior
  EXPECT_LT(settled_m, 100.0);
  EXPECT_GT(d_off, 0.002);
  EXPECT_LT(d_on, 0.5 * d_off);
  EXPECT_LT(d_on, 0.0015);
}

// With a prior std near zero the 22-state filter is the 21-state one (the extra state is the
// only difference between the two instantiations); with 0 the state is absent.
TEST(WheelInsFilter, RadiusScaleStateWithNoPriorIsThe21StateFilter) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  const simulation::ImuSynthesisOptions imu;
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const InsResult a = RunWheelIns(testing::AsData(sim), options);
  options.mounting.wheel_radius_scale_std = 1e-12;
  const InsResult b = RunWheelIns(testing::AsData(sim), options);
  ASSERT_EQ(a.navigation.size(), b.navigation.size());
  double worst = 0.0;
  for (size_t i = 0; i < a.navigation.size(); ++i) {
    worst = std::max(worst, (a.navigation[i].p - b.navigation[i].p).norm());
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(b.summary.wheel_radius_scale_std, 0.0);
  EXPECT_EQ(a.summary.wheel_radius_scale_std, 0.0);
}

// A poor accelerometer (10 mg bias prior, as the WID configs): the static alignment levels the
// sensor on the biased specific force, a tilt error of up to bias / g = 0.57 deg which the
// initial covariance (attitude_std 0.1 deg, uncorrelated) does not admit. In the vehicle frame
// it is a steady g phi along x, and during the first acceleration from standstill the radius
// state reads it as a radius error. alignment.tilt_from_accel_bias correlates the tilt with the
// bias as the alignment made them. Measured (default scenario, one lap, seed 1, radius 1.5 % too
// large): radius scale error at 50 m 4.57 % uncorrelated, 0.54 % correlated; at the end 0.03 %
// correlated (docs/experiments/ins-wheel-radius-scale.md).
TEST(WheelInsFilter, TiltFromAccelBiasKeepsTheFirstAccelerationFromTheRadius) {
  simulation::Scenario sc = testing::LoadScenario("default", {"plan.laps=1"});
  simulation::ImuSynthesisOptions imu;
  imu.accel_bias_mgal = 10000.0;
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu, 1);
  InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const double r_true = options.mounting.wheel_radius_m;
  options.mounting.wheel_radius_m = 1.015 * r_true;
  options.mounting.wheel_radius_scale_std = 0.02;
  const double k_true = r_true / options.mounting.wheel_radius_m - 1.0;
  const auto error_at = [&](const InsResult& r, double distance) {
    for (const NavRecord& n : r.navigation) {
      if (n.distance >= distance) return std::abs(n.wheel_radius_scale - k_true);
    }
    return 1.0;
  };
  const InsResult plain = RunWheelIns(testing::AsData(sim), options);
  options.alignment.tilt_from_accel_bias = true;
  const InsResult correlated = RunWheelIns(testing::AsData(sim), options);
  const double e_plain = error_at(plain, 50.0), e_corr = error_at(correlated, 50.0);
  RecordProperty("radius_error_at_50m_uncorrelated_percent", std::to_string(100.0 * e_plain));
  RecordProperty("radius_error_at_50m_correlated_percent", std::to_string(100.0 * e_corr));
  RecordProperty("final_radius_error_correlated_percent",
                 std::to_string(100.0 * std::abs(correlated.summary.wheel_radius_scale - k_true)));
  EXPECT_LT(e_corr, 0.5 * e_plain);
  EXPECT_LT(std::abs(correlated.summary.wheel_radius_scale - k_true),
            3.0 * correlated.summary.wheel_radius_scale_std);
}
}  // namespace
}  // namespace wheelslam::ins
