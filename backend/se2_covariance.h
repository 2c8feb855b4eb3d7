// First-order propagation of uncertainty through SE(2) composition and inversion (Smith, Self
// and Cheeseman 1990), in the (north, east, heading) coordinates of the relative pose that the
// pose-graph residual uses (backend/relative_pose_cost.h).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

#include "common/pose2.h"

namespace wheelslam::backend {

/// A pose with its covariance (order north, east, heading).
struct UncertainPose2 {
  common::Pose2 pose;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

/// a * b with independent errors: Sigma = Ja Sa Ja^T + Jb Sb Jb^T, where
/// Ja = [1 0 -(y_ab - y_a); 0 1 (x_ab - x_a); 0 0 1] and Jb = [R(theta_a) 0; 0 1].
UncertainPose2 ComposeUncertain(const UncertainPose2& a, const UncertainPose2& b);

/// a^-1: Sigma = J Sa J^T with J = [-R^T  (y', -x')^T; 0 0 -1], (x', y') the inverse's position.
UncertainPose2 InverseUncertain(const UncertainPose2& a);

/// The inverse of a symmetric matrix, symmetrised (a covariance from an information or back).
inline Eigen::Matrix3d SymmetricInverse(const Eigen::Matrix3d& m) {
  const Eigen::Matrix3d inv = m.inverse();
  return 0.5 * (inv + inv.transpose());
}

/// The upper Cholesky factor U of a symmetric positive-definite information matrix (I = U^T U).
/// Returns false when `information` is not symmetric positive definite.
bool UpperCholesky(const Eigen::Matrix3d& information, Eigen::Matrix3d* upper);

}  // namespace wheelslam::backend
