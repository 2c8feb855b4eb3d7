// The residual of one relative-pose constraint between two SE(2) nodes, with analytic Jacobians.
//
// Parameter blocks: x_a = (north_a, east_a, theta_a) = (p_a, theta_a) [m, m, rad], x_b.
// Measurement z = (z_p, z_theta): the pose of b in a's frame. Error
//   e_p     = R(theta_a)^T (p_b - p_a) - z_p
//   e_theta = Wrap(theta_b - theta_a - z_theta)
// whitened by the upper Cholesky factor U of the information I = U^T U:
//   r = U e,  so r^T r = e^T I e  (the Mahalanobis distance, right for any information matrix;
// Ceres's pose_graph_2d multiplies by the lower factor L of I = L L^T, which gives e^T L L^T e
// only by accident when I is diagonal).
#pragma once

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

#include "backend/se2_covariance.h"  // UpperCholesky
#include "common/pose2.h"

namespace wheelslam::backend {

class RelativePoseCost final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  /// `sqrt_information` must be the upper Cholesky factor U of the information (I = U^T U).
  RelativePoseCost(const common::Pose2& measurement, const Eigen::Matrix3d& sqrt_information);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  /// The unwhitened error e for given node values (for reports and tests).
  static Eigen::Vector3d Error(const double* x_a, const double* x_b,
                               const common::Pose2& measurement);

  const common::Pose2& measurement() const { return measurement_; }
  const Eigen::Matrix3d& sqrt_information() const { return sqrt_information_; }

 private:
  common::Pose2 measurement_;
  Eigen::Matrix3d sqrt_information_;
};

}  // namespace wheelslam::backend
