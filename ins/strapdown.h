// Strapdown mechanization in a local-level north-east-down frame (flat Earth, constant gravity,
// optional Earth rotation) for a sensor spinning with a wheel. Each IMU sample is the mean rate
// over the interval ending at its time stamp, so rate x interval is the angle and velocity
// increment; the two-sample coning and sculling corrections (Savage, "Strapdown inertial
// navigation integration algorithm design", JGCD 1998) model the rates as linear over two
// intervals, which keeps the error of a 25 rad/s spin (0.125 rad per 200 Hz sample) at the
// (omega dt)^3 level.
#pragma once

#include <Eigen/Core>

namespace wheelslam::ins {

/// The navigation state: position and velocity of the IMU in NED [m, m/s], its attitude (C_bn:
/// sensor to navigation frame), and the sensor error estimates.
struct NavState {
  double time = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Matrix3d C_bn = Eigen::Matrix3d::Identity();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();    ///< [rad/s]
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();   ///< [m/s^2]
  Eigen::Vector3d gyro_scale = Eigen::Vector3d::Zero();   ///< [-], measured = (1 + s) true + b
  Eigen::Vector3d accel_scale = Eigen::Vector3d::Zero();  ///< [-]
};

/// Angle and velocity increments of one sample interval (already corrected for the estimated
/// sensor errors), in the sensor frame at the interval's start.
struct Increment {
  Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();  ///< [rad]
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();      ///< [m/s]
  double dt = 0.0;                                   ///< [s]
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& w);
/// Rotation matrix of a rotation vector (Rodrigues).
Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& phi);
/// Rotation vector of a rotation matrix (angle < pi).
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);

/// One mechanization step from the state at the start of `cur` to its end: coning-corrected
/// rotation vector phi = dtheta_k + dtheta_{k-1} x dtheta_k / 12; velocity increment
/// dv_k + (1 - cos|phi|)/|phi|^2 phi x dv_k + (1 - sin|phi|/|phi|)/|phi|^2 phi x (phi x dv_k)
/// (rotation compensation to all orders for a fixed spin axis) + (dtheta_{k-1} x dv_k +
/// dv_{k-1} x dtheta_k) / 12 (sculling); gravity, Earth rate `w_ie_n` and Coriolis in NED;
/// trapezoidal position. `prev` is the previous interval (zero at the first).
void StrapdownStep(const Increment& prev, const Increment& cur, const Eigen::Vector3d& gravity_n,
                   const Eigen::Vector3d& w_ie_n, NavState* state);

}  // namespace wheelslam::ins
