#include "backend/relative_pose_cost.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <utility>

#include "common/angles.h"

namespace wheelslam::backend {

RelativePoseCost::RelativePoseCost(const common::Pose2& measurement,
                                   const Eigen::Matrix3d& sqrt_information)
    : measurement_(measurement), sqrt_information_(sqrt_information) {}

Eigen::Vector3d RelativePoseCost::Error(const double* x_a, const double* x_b,
                                        const common::Pose2& z) {
  const double c = std::cos(x_a[2]), s = std::sin(x_a[2]);
  const double dn = x_b[0] - x_a[0], de = x_b[1] - x_a[1];
  return {c * dn + s * de - z.north, -s * dn + c * de - z.east,
          common::WrapAngle(x_b[2] - x_a[2] - z.heading)};
}

bool RelativePoseCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const double* x_a = parameters[0];
  const double* x_b = parameters[1];
  const double c = std::cos(x_a[2]), s = std::sin(x_a[2]);
  const double dn = x_b[0] - x_a[0], de = x_b[1] - x_a[1];
  const Eigen::Vector3d e(c * dn + s * de - measurement_.north,
                          -s * dn + c * de - measurement_.east,
                          common::WrapAngle(x_b[2] - x_a[2] - measurement_.heading));
  const Eigen::Matrix3d& u = sqrt_information_;
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = u * e;
  if (jacobians == nullptr) return true;

  // de/dx_b = [R^T 0; 0 1]; de/dx_a = [-R^T  dR^T/dtheta (p_b - p_a); 0 -1]. Each whitened by U
  // (row-major blocks, as Ceres expects).
  using Mat33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    Mat33 de_dxa;
    de_dxa << -c, -s, -s * dn + c * de, s, -c, -c * dn - s * de, 0.0, 0.0, -1.0;
    Eigen::Map<Mat33> j(jacobians[0]);
    j = u * de_dxa;
  }
  if (jacobians[1] != nullptr) {
    Mat33 de_dxb;
    de_dxb << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
    Eigen::Map<Mat33> j(jacobians[1]);
    j = u * de_dxb;
  }
  return true;
}


CoupledRelativePoseCost::CoupledRelativePoseCost(const common::Pose2& measurement,
                                                 const Eigen::Matrix3d& sqrt_information,
                                                 std::vector<Eigen::Vector3d> jacobians)
    : measurement_(measurement),
      sqrt_information_(sqrt_information),
      couplings_(std::move(jacobians)) {
  set_num_residuals(3);
  mutable_parameter_block_sizes()->assign(2, 3);
  for (size_t j = 0; j < couplings_.size(); ++j) mutable_parameter_block_sizes()->push_back(1);
}

namespace {

// z + sum_j J_j x_j (heading not wrapped: RelativePoseCost wraps the whole difference).
common::Pose2 Shifted(const common::Pose2& z, const std::vector<Eigen::Vector3d>& jacobians,
                      const double* const* scalars) {
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (size_t j = 0; j < jacobians.size(); ++j) shift += jacobians[j] * scalars[j][0];
  return {z.north + shift.x(), z.east + shift.y(), z.heading + shift.z()};
}

}  // namespace

Eigen::Vector3d CoupledRelativePoseCost::Error(const double* x_a, const double* x_b,
                                               const common::Pose2& z,
                                               const std::vector<Eigen::Vector3d>& jacobians,
                                               const double* const* scalars) {
  return RelativePoseCost::Error(x_a, x_b, Shifted(z, jacobians, scalars));
}

bool CoupledRelativePoseCost::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  // The pose part is RelativePoseCost's with the shifted measurement; each scalar enters the
  // error as -J_j x_j, so its whitened Jacobian is -U J_j.
  const RelativePoseCost pose_cost(Shifted(measurement_, couplings_, parameters + 2),
                                   sqrt_information_);
  double* pose_jacobians[2] = {jacobians != nullptr ? jacobians[0] : nullptr,
                               jacobians != nullptr ? jacobians[1] : nullptr};
  pose_cost.Evaluate(parameters, residuals, jacobians != nullptr ? pose_jacobians : nullptr);
  if (jacobians == nullptr) return true;
  for (size_t j = 0; j < couplings_.size(); ++j) {
    if (jacobians[2 + j] == nullptr) continue;
    Eigen::Map<Eigen::Vector3d> j_scalar(jacobians[2 + j]);
    j_scalar = -(sqrt_information_ * couplings_[j]);
  }
  return true;
}

bool ScalarStepCost::Evaluate(double const* const* parameters, double* residuals,
                              double** jacobians) const {
  residuals[0] = (parameters[1][0] - phi_ * parameters[0][0]) * inverse_std_;
  if (jacobians != nullptr) {
    if (jacobians[0] != nullptr) jacobians[0][0] = -phi_ * inverse_std_;
    if (jacobians[1] != nullptr) jacobians[1][0] = inverse_std_;
  }
  return true;
}

bool ScalarStepAboutMeanCost::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  const double m = parameters[2][0];
  residuals[0] = ((parameters[1][0] - m) - phi_ * (parameters[0][0] - m)) * inverse_std_;
  if (jacobians != nullptr) {
    if (jacobians[0] != nullptr) jacobians[0][0] = -phi_ * inverse_std_;
    if (jacobians[1] != nullptr) jacobians[1][0] = inverse_std_;
    if (jacobians[2] != nullptr) jacobians[2][0] = (phi_ - 1.0) * inverse_std_;
  }
  return true;
}

bool ScalarPriorCost::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  residuals[0] = parameters[0][0] * inverse_std_;
  if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = inverse_std_;
  return true;
}

}  // namespace wheelslam::backend
