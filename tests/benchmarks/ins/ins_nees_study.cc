// The measurement behind docs/experiments/ins-nees-consistency.md (a study, not a test):
//   NEES_SEEDS=48 NEES_SPEED=0.002 build/tests/benchmarks/ins/ins_nees_study
// The horizontal NEES of one lap of the default scenario per seed (from 20 s on), split along
// the eigenvectors of the position covariance (each axis averages 1 when consistent), and the
// heading's NEES. NEES_ONLY=gyro_scale,accel_scale,gyro_bias,accel_bias,arw,vrw simulates only
// the named sensor errors (the others off, the filter at its floors); NEES_TAU_H overrides the
// filter's correlation time [h]; NEES_VERBOSE=1 prints the final heading and gyro scale factors.
// The test that bounds the NEES in CI is tests/ins/filter_test.cc
// PositionNeesIsConsistentOnSimulatedDrives.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <Eigen/Dense>

#include "common/angles.h"
#include "common/random.h"
#include "ins/wheel_ins.h"
#include "sim_helpers.h"

namespace wheelslam::ins {
namespace {

void Study() {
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

}  // namespace
}  // namespace wheelslam::ins

int main() {
  wheelslam::ins::Study();
  return 0;
}
