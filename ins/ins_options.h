// Options of the wheel-mounted inertial navigator (Wheel-INS, paper Sec. III-A): the sensor's
// mounting on the wheel, its error model, the initial alignment, the filter's updates and the DR
// output. Plain structs with SI fields; apps/ins_options.cc's table maps the YAML keys and their
// units to them and holds each key's range (ins/README.md's key table comes from it).
#pragma once

#include <limits>
#include <string>

#include <Eigen/Core>

#include "common/angles.h"
#include "ins/heading_source.h"
#include "ins/imu_reader.h"

namespace wheelslam::ins {

/// How the IMU sits on the wheel.
struct MountingOptions {
  /// Unit vector of the sensor axis along the wheel's rotation vector when the vehicle drives
  /// forward (it points to the vehicle's left): the gyro reads +v/r about it. Written "+z", "-x"..
  Eigen::Vector3d axle_axis = Eigen::Vector3d(0.0, 0.0, 1.0);
  /// The wheel centre in the sensor frame [m] (the lever arm), each |.| <= 1.
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();
  double wheel_radius_m = 0.3;  ///< effective rolling radius [m], (0, 2]
  /// Prior std of the radius scale error k (true radius = wheel_radius_m x (1 + k)) [-], [0, 0.2]:
  /// > 0 adds it to the filter as a 22nd state (a random constant); 0 = the 21-state filter.
  double wheel_radius_scale_std = 0.0;
};

/// The IMU error model as first-order Gauss-Markov processes (SI: rad/s, m/s^2, s); the defaults
/// are a consumer MEMS IMU's (ICM20602 class, the Wheel-INS sensor), written in the units the
/// config keys take (apps/ins_options.cc).
struct ImuErrorOptions {
  double rate_hz = 200.0;                                  ///< nominal sample rate [Hz]
  double gyro_arw = common::DegToRad(0.24) / 60.0;         ///< angle random walk [rad/sqrt(s)]
  double accel_vrw = 0.24 / 60.0;                          ///< velocity random walk [m/s/sqrt(s)]
  double gyro_bias_std = common::DegToRad(10.0) / 3600.0;  ///< bias instability [rad/s]
  double accel_bias_std = 1000.0 * 1e-5;                   ///< [m/s^2]
  double gyro_scale_std = 1000.0 * 1e-6;                   ///< scale factor std [-]
  double accel_scale_std = 1000.0 * 1e-6;                  ///< [-]
  double correlation_time_s = 1.0 * 3600.0;                ///< of all biases and scale factors [s]
};

struct AlignmentOptions {
  /// Length of the static start used for the alignment [s]; NaN = detected (the samples before
  /// the wheel first turns, less 0.5 s).
  double static_duration_s = std::numeric_limits<double>::quiet_NaN();
  double min_static_s = 5.0;                ///< shortest static start accepted [s], > 0
  double motion_threshold_radps = common::DegToRad(17.0);  ///< wheel rate that counts as moving
  double initial_heading_rad = 0.0;         ///< vehicle heading at the start [rad]
  /// initial_heading_deg: auto: the heading from the input instead (imu_file.heading_column
  /// over the static start, else heading_track); initial_heading_rad is then unused.
  bool initial_heading_auto = false;
  HeadingTrackOptions heading_track;        ///< the position track of `auto` (file empty: none)
  double attitude_std_rad = common::DegToRad(0.1);  ///< initial roll/pitch std [rad]
  double heading_std_rad = common::DegToRad(0.1);   ///< initial heading std [rad]
  /// The static alignment's roll / pitch take up the horizontal accelerometer bias (tilt error =
  /// bias / g): with true, the initial covariance says so (attitude and accel bias correlated,
  /// the tilt variance grown by the bias's); false: independent (attitude_std_rad alone).
  bool tilt_from_accel_bias = false;
  /// Earth rotation: latitude [rad]; NaN = ignored (simulated data).
  double latitude_rad = std::numeric_limits<double>::quiet_NaN();
  double gravity_mps2 = 9.80665;            ///< local gravity [m/s^2], [9.7, 9.9]
};

struct UpdateOptions {
  double interval_s = 0.05;      ///< between wheel-speed / NHC updates [s], > 0
  /// Window of the wheel-speed measurement, centred on the update time (no lag) [s], >= 0
  /// (0 = the one sample at the update).
  double speed_window_s = 0.05;
  double speed_std_mps = 0.05;   ///< wheel-speed noise [m/s], > 0
  double nhc_std_mps = 0.05;     ///< lateral / vertical velocity noise [m/s], > 0
};

struct DrOutputOptions {
  double row_spacing_m = 0.5;       ///< travelled distance between DR rows [m], (0, 10]
  int roll_lowpass_order = 4;       ///< Butterworth order (even, 2..8; 0 = none)
  double roll_lowpass_cutoff = 0.04;  ///< normalised cutoff (fraction of Nyquist), (0, 1)
  /// Sign of the DR roll column against the vehicle's roll (FRD, right side down positive): -1
  /// (the shipped Seq. 1 file: positive when the left side is lower).
  double roll_sign = -1.0;
  double navigation_rate_hz = 10.0;   ///< rows of navigation.csv per second (0 = every sample)
};

struct InsOptions {
  ImuFileOptions file;
  MountingOptions mounting;
  ImuErrorOptions imu;
  AlignmentOptions alignment;
  UpdateOptions update;
  DrOutputOptions output;
  /// The rules that are not a key's range (those are checked where the keys are read,
  /// apps/ins_options.cc): the IMU file's and heading track's options, the axle a unit axis, the
  /// lever arm, an `auto` heading's source, the low-pass order and the roll sign.
  void Validate() const;
};

}  // namespace wheelslam::ins
