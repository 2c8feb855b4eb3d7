// The Wheel-INS measurement (paper Sec. III-A): the velocity of the wheel centre in the vehicle
// frame, predicted from the INS as h = C_nv (v + C_bn (omega x lever_arm)) and measured as
// z = [r spin, 0, 0] (the wheel speed forward; the non-holonomic constraint: no lateral, no
// vertical velocity). The innovation z - h and the nonzero blocks of its Jacobian H in the
// error state [dp, dv, phi, b_g, b_a, s_g, s_a, (k)] of ins/wheel_ins.cc.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "ins/imu_data.h"
#include "ins/ins_options.h"
#include "ins/strapdown.h"

namespace wheelslam::ins {

struct WheelVelocityMeasurement {
  /// The corrected rate at the update time (the mean of samples k and k+1, centred on t_k): the
  /// lever-arm rate, and the rate the output row is recorded with [rad/s].
  Eigen::Vector3d gyro_centred = Eigen::Vector3d::Zero();
  Eigen::Vector3d innovation = Eigen::Vector3d::Zero();  ///< z - h [m/s]
  Eigen::Matrix3d H_v = Eigen::Matrix3d::Zero();         ///< block of dv
  Eigen::Matrix3d H_phi = Eigen::Matrix3d::Zero();       ///< block of the attitude error phi
  Eigen::Matrix3d H_bg = Eigen::Matrix3d::Zero();        ///< block of the gyro bias
  Eigen::Matrix3d H_sg = Eigen::Matrix3d::Zero();        ///< block of the gyro scale factors
  double H_k = 0.0;  ///< entry (0, k) of the wheel-radius scale (used by the 22-state filter)
};

/// The measurement at sample k: the wheel speed from the axle rate over samples
/// k - half_window + 1 .. k + half_window (centred on t_k, so no lag), with the radius
/// mounting.wheel_radius_m x (1 + radius_scale) (radius_scale 0 in the 21-state filter, where
/// the product is the radius exactly). Needs half_window - 1 <= k and k + half_window < size.
WheelVelocityMeasurement MeasureWheelVelocity(const std::vector<ImuSample>& samples, size_t k,
                                              long half_window, const NavState& x,
                                              const MountingOptions& mounting,
                                              double radius_scale);

}  // namespace wheelslam::ins
