// The strapdown mechanization on motions with exact increments: a static sensor stays put; a pure
// spin about the axle at 25 rad/s (a wheel at 8 m/s) integrates to the right wheel angle with
// gravity rotating through the sensor; a drive on a constant bank gives that bank.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "common/angles.h"
#include "ins/dr_resampler.h"
#include "ins/strapdown.h"
#include "ins/wheel_ins.h"
#include "sim_helpers.h"

namespace wheelslam::ins {
namespace {

constexpr double kG = 9.80665;

Eigen::Matrix3d Euler(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Exact velocity increment of a sensor turning at constant body rate w over dt, starting at
// attitude C0, in a constant specific force f_n: int_0^dt exp(-[w x] t) dt C0^T f_n.
Eigen::Vector3d ExactDv(const Eigen::Matrix3d& C0, const Eigen::Vector3d& w, double dt,
                        const Eigen::Vector3d& f_n) {
  const Eigen::Matrix3d W = Skew(w);
  const double a = w.norm() * dt, wn2 = w.squaredNorm();
  const Eigen::Matrix3d I =
      dt * Eigen::Matrix3d::Identity() - (1.0 - std::cos(a)) / wn2 * W +
      (dt - std::sin(a) / w.norm()) / wn2 * W * W;
  return I * (C0.transpose() * f_n);
}

TEST(Strapdown, StaticImuStaysPut) {
  const Eigen::Vector3d g_n(0.0, 0.0, kG);
  NavState x;
  x.C_bn = Euler(common::DegToRad(10.0), common::DegToRad(-5.0), common::DegToRad(30.0));
  const Eigen::Matrix3d C0 = x.C_bn;
  const double dt = 0.005;
  const Increment inc{Eigen::Vector3d::Zero(), C0.transpose() * (-g_n) * dt, dt};
  Increment prev;
  for (int k = 0; k < 120000; ++k) {  // 10 min
    StrapdownStep(k == 0 ? Increment{} : prev, inc, g_n, Eigen::Vector3d::Zero(), &x);
    prev = inc;
  }
  EXPECT_LT(x.p.norm(), 1e-6);
  EXPECT_LT(x.v.norm(), 1e-9);
  EXPECT_LT((x.C_bn - C0).norm(), 1e-12);
  EXPECT_NEAR(x.time, 600.0, 1e-6);
}

TEST(Strapdown, PureSpinAboutTheAxleGivesTheWheelAngle) {
  // Sensor at the wheel centre, its z axis the axle (pointing west: the vehicle faces north),
  // spinning at 25 rad/s for 10 s: 250 rad, gravity turning through x and y 40 times.
  const Eigen::Vector3d g_n(0.0, 0.0, kG);
  const Eigen::Vector3d w(0.0, 0.0, 25.0);
  NavState x;
  x.C_bn = Euler(common::DegToRad(90.0), 0.0, 0.0);  // z -> -east (west), y -> down
  const Eigen::Matrix3d C0 = x.C_bn;
  const double dt = 0.005;
  Increment prev;
  Eigen::Matrix3d C_true = C0;
  for (int k = 0; k < 2000; ++k) {
    const Increment inc{w * dt, ExactDv(C_true, w, dt, -g_n), dt};
    StrapdownStep(k == 0 ? Increment{} : prev, inc, g_n, Eigen::Vector3d::Zero(), &x);
    prev = inc;
    C_true = C_true * ExpSO3(w * dt);
  }
  const Eigen::Vector3d turned = LogSO3(C0.transpose() * x.C_bn);
  const double expected = common::WrapAngle(250.0);
  EXPECT_NEAR(turned.z(), expected, 1e-9);
  EXPECT_NEAR(turned.head<2>().norm(), 0.0, 1e-9);
  // The rotating gravity integrates to nothing: the first-order rotation compensation alone
  // (1/2 dtheta x dv) would leave (w dt)^2 / 6 of g, 0.025 m/s^2, here in the second order.
  EXPECT_LT(x.v.norm(), 2e-3);
  EXPECT_LT(x.p.norm(), 0.01);
}

TEST(WheelIns, ConstantBankDriveGivesTheBank) {
  // One straight 600 m road whose surface falls at 2 deg everywhere (the crown far to the left),
  // driven at 8 m/s (25 rad/s on a 0.32 m wheel), clean sensor.
  simulation::Scenario sc;
  sc.name = "bank";
  simulation::RoadOptions road;
  road.name = "road";
  road.points = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(600.0, 0.0)};
  road.crown_offset_m = -50.0;
  road.crown_roll_deg = -2.0;
  sc.roads = {road};
  simulation::LegOptions leg;
  leg.text = "road forward";
  leg.road = "road";
  sc.plan.legs = {leg};
  sc.plan.lane_offset_std_m = 0.0;
  sc.plan.lane_wander_std_m = 0.0;
  sc.vehicle.speed_mps = 8.0;
  sc.vehicle.speed_variation = 0.0;
  sc.terrain.crossfall_std_deg = sc.terrain.lane_std_deg = sc.terrain.bank_std_deg = 0.0;
  sc.terrain.superelevation_deg = 0.0;
  const simulation::ImuSynthesisOptions imu = testing::CleanImu();
  const simulation::ImuSynthesisResult sim = simulation::SynthesizeImu(sc, imu);
  const double bank = sim.truth[sim.truth.size() / 2].bank;
  ASSERT_NEAR(std::abs(bank), common::DegToRad(2.0), 1e-6);
  const InsOptions options = testing::OptionsFor(sc, imu, sim.truth.front().heading);
  const InsResult result = RunWheelIns(testing::AsData(sim), options);
  const std::vector<common::DrRow> rows = ResampleToDr(result.track, options.output, "bank");
  ASSERT_GT(rows.size(), 1000u);
  double worst = 0.0;
  for (size_t i = 20; i + 20 < rows.size(); ++i) worst = std::max(worst, std::abs(rows[i].roll - bank));
  EXPECT_LT(common::RadToDeg(worst), 0.01);
  EXPECT_GT(result.summary.max_speed_mps, 7.9);
  // The same bank in the navigation result (FRD roll = -bank).
  EXPECT_NEAR(result.navigation[result.navigation.size() / 2].roll, -bank, common::DegToRad(0.01));
}

}  // namespace
}  // namespace wheelslam::ins
