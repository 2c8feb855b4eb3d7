// Raw wheel-mounted IMU data for a scenario: the IMU spins with the wheel about the axle while
// the vehicle drives the scenario's route (its timing, heading and terrain bank; flat: no road
// slope). The true motion is built on a fine time grid (substeps per IMU interval): wheel-centre
// position, vehicle heading and bank, wheel angle s / r; the sensor's attitude
//   C_bn = Rz(heading) Rx(-bank) Ry(-wheel angle) C_wb   (FRD vehicle frame; bank in the DR
//                                                         convention, left side down positive)
// and position wheel centre - C_bn lever_arm. Between grid points the body rate is constant and
// the acceleration too, so the increments (gyro: the rotation vectors; accelerometer: the
// rotated specific force integrated in closed form) are exact for that motion: gravity, the
// centripetal and tangential terms at the lever arm, the vehicle's accelerations. Each sample is
// the increment over its interval divided by the interval (a rate, as real IMUs output), then
// scale factor, Gauss-Markov bias and white noise are applied.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/imu_sample.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation {

struct ImuSynthesisOptions {
  bool enabled = true;
  double rate_hz = 200.0;          ///< [Hz], [50, 2000]
  int substeps = 4;                ///< fine-grid steps per sample, 1..64
  double static_start_s = 10.0;    ///< standing still before the route starts [s], >= 0
  double static_end_s = 2.0;       ///< and after it ends [s], >= 0
  /// The sensor axis along the wheel's rotation vector when driving forward (points left).
  Eigen::Vector3d axle_axis = Eigen::Vector3d(0.0, 0.0, 1.0);
  /// The wheel centre in the sensor frame [m] (lever arm), each |.| <= 0.5.
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d(0.02, -0.01, 0.005);
  double initial_wheel_angle_deg = 30.0;  ///< of the sensor about the axle at the start
  double gravity_mps2 = 9.80665;
  // Sensor errors (0 = none): white noise, Gauss-Markov biases (stationary start), constant
  // scale factors; defaults of a consumer MEMS IMU (ICM20602 class, the Wheel-INS sensor).
  double gyro_arw_deg_per_sqrt_h = 0.24;
  double accel_vrw_mps_per_sqrt_h = 0.24;
  double gyro_bias_deg_per_h = 10.0;
  double accel_bias_mgal = 1000.0;
  double gyro_scale_ppm = 1000.0;
  double accel_scale_ppm = 1000.0;
  double correlation_time_h = 1.0;

  /// Throws ConfigError naming the key (imu.<field>).
  void Validate() const;
};

/// The truth at one output instant: the wheel centre (what the DR rows describe).
struct ImuTruth {
  double time = 0.0;
  /// [m] from the route's start point (from Scenario::frame_origin when it is set)
  double north = 0.0, east = 0.0;
  double heading = 0.0;            ///< [rad], wrapped
  double bank = 0.0;               ///< [rad], DR convention (the terrain's roll)
  double distance = 0.0;           ///< true distance travelled [m]
  double speed = 0.0;              ///< [m/s]
};

struct ImuSynthesisResult {
  std::vector<common::ImuSample> samples;
  std::vector<ImuTruth> truth;  ///< every `truth_every` samples
};

/// Synthesizes the IMU record of `scenario` (the same route, timing and terrain as Simulate()).
/// Truth rows are kept every `truth_every` IMU samples.
ImuSynthesisResult SynthesizeImu(const Scenario& scenario, const ImuSynthesisOptions& options,
                                 int truth_every = 10);

}  // namespace wheelslam::simulation
