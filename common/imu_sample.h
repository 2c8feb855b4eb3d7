// One raw IMU sample (the Wheel-INS record: time, gyro x y z, accelerometer x y z; SI, rates not
// increments, each the mean over the interval ending at its time stamp) and the Wheel-INS binary
// encoding (little-endian float64 x 7). Shared by the simulator (writer) and ins/ (reader).
#pragma once

#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace wheelslam::common {

struct ImuSample {
  double time = 0.0;                                ///< [s]
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< angular rate [rad/s], sensor frame
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< specific force [m/s^2], sensor frame
};

/// Samples in the Wheel-INS binary format (little-endian hosts).
inline std::string EncodeImuBinary(const std::vector<ImuSample>& samples) {
  std::string out(samples.size() * 7 * sizeof(double), '\0');
  char* p = out.data();
  for (const ImuSample& s : samples) {
    const double r[7] = {s.time,      s.gyro.x(),  s.gyro.y(), s.gyro.z(),
                         s.accel.x(), s.accel.y(), s.accel.z()};
    std::memcpy(p, r, sizeof r);
    p += sizeof r;
  }
  return out;
}

}  // namespace wheelslam::common
