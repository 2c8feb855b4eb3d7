#include "backend/relative_pose_cost.h"

#include <Eigen/Cholesky>
#include <cmath>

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


}  // namespace wheelslam::backend
