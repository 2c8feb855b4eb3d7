// Raw IMU samples as the inertial navigator consumes them: SI units in the sensor frame, rates
// (not increments), each the mean over the interval that ends at its time stamp.
#pragma once

#include <string>
#include <vector>

#include "common/imu_sample.h"

namespace wheelslam::ins {

using common::ImuSample;

/// A validated IMU record and where it came from. `rows[i]` is the 1-based line (text) or
/// 0-based record (binary) of sample i in the file, for error messages.
struct ImuData {
  std::string source;
  std::vector<ImuSample> samples;
  std::vector<long> rows;
  /// Vehicle heading per sample [rad] when the file has a heading column
  /// (imu_file.heading_column), else empty.
  std::vector<double> heading;
  int dropped_saturated = 0;  ///< rows dropped as saturated (only with drop_saturated)
};

}  // namespace wheelslam::ins
