// Odometry from the DR rows: the reference dead reckoning (frontend-reference.md, "Reference dead
// reckoning") and the uncertainty of each row's increment under the front-end's motion model.
//
// Row i >= 1 moves the vehicle by (in the frame of row i - 1)
//   x = d_i cos(dphi_i / 2),  y = d_i sin(dphi_i / 2),  theta = dphi_i,
// which composed onto row i - 1 is exactly the reference's update (phi = h + dphi_i / 2;
// north += d_i cos(phi); east += d_i sin(phi); h += dphi_i). The motion model perturbs d_i with
// std sigma_d = distance_std_ratio * d_i and dphi_i with sigma_h, the midpoint angle staying
// nominal, so the increment's covariance is J diag(sigma_d^2, sigma_h^2) J^T with
// J = [cos(dphi/2) 0; sin(dphi/2) 0; 0 1], plus a small lateral term sigma_l^2 on y. Each std is
// floored (the front-end may run noise-free, and a graph needs positive-definite information).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "backend/se2_covariance.h"
#include "common/angles.h"
#include "common/dr_types.h"
#include "common/pose2.h"

namespace wheelslam::backend {

// The floors and the lateral term, calibrations (docs/experiments/backend-calibration.md): a
// graph needs positive-definite information when the front-end runs noise-free, and the floors
// sit below every Wheel-INS's per-row noise measured on the simulator and Seq. 1 (0.02 deg per
// row is also the heading noise evaluation/odometry_check.py reads from real revisits).
constexpr double kMinDistanceStdM = 0.01;           ///< floor of sigma_d [m]
constexpr double kMinHeadingIncrementStdDeg = 0.02;  ///< floor of sigma_h [deg]
constexpr double kLateralStdM = 0.002;              ///< sigma_l per row [m]

struct OdometryNoise {
  double distance_std_ratio = 0.05;                           ///< sigma_d = ratio * d [-], >= 0
  double heading_increment_std_rad = common::DegToRad(0.05);  ///< sigma_h per row [rad], >= 0
  double min_distance_std_m = kMinDistanceStdM;               ///< floor of sigma_d [m], > 0
  /// floor of sigma_h [rad], > 0
  double min_heading_increment_std_rad = common::DegToRad(kMinHeadingIncrementStdDeg);
  double lateral_std_m = kLateralStdM;  ///< sigma_l per row [m], > 0
};

/// The reference dead reckoning of rows [0, num_rows): row 0 at the origin with heading h0.
std::vector<common::Pose2> DeadReckon(const std::vector<common::DrRow>& rows, int num_rows,
                                      double initial_heading_rad);

/// Row i's motion in the frame of row i - 1 (i >= 1), with its covariance.
UncertainPose2 RowIncrement(const common::DrRow& row, const OdometryNoise& noise);

/// The pose of row `to` in the frame of row `from` (from <= to) composed from the increments,
/// with the propagated covariance (zero when from == to).
UncertainPose2 ChainIncrements(const std::vector<UncertainPose2>& increments, int from, int to);

/// How the pose of row `to` in the frame of row `from` (from <= to), composed from the DR rows,
/// changes with Wheel-INS's correlated errors, to first order about zero: a heading-rate bias b
/// [rad per metre travelled], each row's heading increment read as dphi - b d, and a distance
/// scale error s (measured / true - 1), each distance read as d (1 - s). `heading_rate` is
/// d(north, east, heading)/db, `scale` d(north, east, heading)/ds (heading 0); `length` the
/// distance travelled [m].
struct OdometryBiasJacobians {
  Eigen::Vector3d heading_rate = Eigen::Vector3d::Zero();
  Eigen::Vector3d scale = Eigen::Vector3d::Zero();
  double length = 0.0;
};
OdometryBiasJacobians ChainBiasJacobians(const std::vector<common::DrRow>& rows, int from, int to);

/// Pose of row `to` in the frame of row `from`, for either order (inverting the chain if to <
/// from).
UncertainPose2 RelativeOdometry(const std::vector<UncertainPose2>& increments, int from, int to);

}  // namespace wheelslam::backend
