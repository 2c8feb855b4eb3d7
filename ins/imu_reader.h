// Readers of raw IMU files: the Wheel-INS binary (little-endian float64 x 7 per sample: time [s],
// gyro x y z [rad/s], accelerometer x y z [m/s^2]) and CSV with named columns and stated units
// (e.g. the WID files: `sep=,` line, header, deg/s and m/s^2, microsecond device clock).
// Every sample is checked: finite values, time strictly increasing, no gap longer than
// max_gap_s, no saturated value. Errors are common::DataError naming file and row.
#pragma once

#include <string>

#include "common/angles.h"
#include "ins/imu_data.h"

namespace wheelslam::ins {

struct ImuFileOptions {
  /// binary (Wheel-INS float64 x 7) | csv | auto (csv for .csv/.txt, binary otherwise).
  std::string format = "auto";
  /// CSV column names (header line); the time column and the six sensor columns.
  std::string time_column = "time";
  std::string gyro_columns[3] = {"gyro_x", "gyro_y", "gyro_z"};
  std::string accel_columns[3] = {"accel_x", "accel_y", "accel_z"};
  /// Seconds per unit of the time column (1e-6 for a microsecond clock), > 0.
  double time_scale = 1.0;
  /// Units of the CSV columns: gyro "rad/s" | "deg/s"; accel "m/s^2" | "g".
  std::string gyro_unit = "rad/s";
  std::string accel_unit = "m/s^2";
  /// Optional column of the vehicle heading (a heading source for
  /// alignment.initial_heading_deg: auto), from north towards east; empty = none. CSV only.
  std::string heading_column;
  std::string heading_unit = "deg";  ///< deg | rad
  /// Data rows skipped after the header (e.g. WID's all-zero first row), >= 0.
  int skip_rows = 0;
  /// Saturation limits in SI after unit conversion: |component| > limit is a saturated sample.
  double gyro_limit_radps = common::DegToRad(2000.0);
  double accel_limit_mps2 = 156.9;   ///< 16 g
  /// Saturated samples are an error (false) or dropped and counted (true; the gap check then
  /// applies to what remains).
  bool drop_saturated = false;
  /// Largest allowed interval between consecutive samples [s], > 0.
  double max_gap_s = 0.05;

  /// Throws ConfigError naming the key (prefix + field) and the broken rule.
  void Validate(const std::string& prefix) const;
};

/// Reads and validates an IMU file. Throws DataError ("FILE: row N: ...") on bad data.
ImuData ReadImuFile(const std::string& path, const ImuFileOptions& options);


}  // namespace wheelslam::ins
