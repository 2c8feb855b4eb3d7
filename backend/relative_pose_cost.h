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
#include <vector>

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

/// A relative-pose constraint whose measurement depends linearly on scalar states (Wheel-INS's
/// correlated errors: a heading-rate bias, a distance scale): z(x) = z + sum_j J_j x_j, so
///   e = Error(x_a, x_b, z) - sum_j J_j x_j   (heading wrapped once, on the whole difference),
/// r = U e. Parameter blocks: x_a (3), x_b (3), then one block of size 1 per coupled scalar.
class CoupledRelativePoseCost final : public ceres::CostFunction {
 public:
  /// `jacobians[j]` = dz/dx_j of the j-th scalar block; `sqrt_information` the upper factor.
  CoupledRelativePoseCost(const common::Pose2& measurement, const Eigen::Matrix3d& sqrt_information,
                          std::vector<Eigen::Vector3d> jacobians);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  /// The unwhitened error e for given pose and scalar values (`scalars[j]` for coupling j).
  static Eigen::Vector3d Error(const double* x_a, const double* x_b,
                               const common::Pose2& measurement,
                               const std::vector<Eigen::Vector3d>& jacobians,
                               const double* const* scalars);

 private:
  common::Pose2 measurement_;
  Eigen::Matrix3d sqrt_information_;
  std::vector<Eigen::Vector3d> couplings_;
};

/// A Gaussian factor on scalar states: r = (x_b - phi x_a) / std (a first-order Gauss-Markov
/// step when 0 < phi < 1, a random walk when phi = 1).
class ScalarStepCost final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  ScalarStepCost(double phi, double std) : phi_(phi), inverse_std_(1.0 / std) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double phi_, inverse_std_;
};

/// A Gauss-Markov step about a mean that is itself a state m: r = ((x_b - m) - phi (x_a - m)) /
/// std. Blocks: x_a, x_b, m. (A prior of x_b about m is ScalarStepCost(1, std) on (m, x_b).)
class ScalarStepAboutMeanCost final : public ceres::SizedCostFunction<1, 1, 1, 1> {
 public:
  ScalarStepAboutMeanCost(double phi, double std) : phi_(phi), inverse_std_(1.0 / std) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double phi_, inverse_std_;
};

/// A zero-mean Gaussian prior on one scalar state: r = x / std.
class ScalarPriorCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  explicit ScalarPriorCost(double std) : inverse_std_(1.0 / std) {}
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double inverse_std_;
};

}  // namespace wheelslam::backend
