#include "backend/relative_pose_cost.h"

#include <cmath>

#include <Eigen/Cholesky>

#include "common/angles.h"

namespace wheelslam::backend {

RelativePoseCost::RelativePoseCost(const common::Pose2& measurement,
                                   const Eigen::Matrix3d& sqrt_information)
    : measurement_(measurement), sqrt_information_(sqrt_information) {}

Eigen::Vector3d RelativePoseCost::Error(const double* p_a, double theta_a, const double* p_b,
                                        double theta_b, const common::Pose2& z) {
  const double c = std::cos(theta_a), s = std::sin(theta_a);
  const double dn = p_b[0] - p_a[0], de = p_b[1] - p_a[1];
  return {c * dn + s * de - z.north, -s * dn + c * de - z.east,
          common::WrapAngle(theta_b - theta_a - z.heading)};
}

bool RelativePoseCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  const double* p_a = parameters[0];
  const double theta_a = parameters[1][0];
  const double* p_b = parameters[2];
  const double theta_b = parameters[3][0];
  const double c = std::cos(theta_a), s = std::sin(theta_a);
  const double dn = p_b[0] - p_a[0], de = p_b[1] - p_a[1];
  const Eigen::Vector3d e(c * dn + s * de - measurement_.north,
                          -s * dn + c * de - measurement_.east,
                          common::WrapAngle(theta_b - theta_a - measurement_.heading));
  const Eigen::Matrix3d& u = sqrt_information_;
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = u * e;
  if (jacobians == nullptr) return true;

  // de/dp_b = [R^T; 0], de/dp_a = -de/dp_b; de/dtheta_a = [dR^T/dtheta (p_b - p_a); -1];
  // de/dtheta_b = [0; 0; 1]. Each whitened by U (row-major blocks, as Ceres expects).
  using Mat32 = Eigen::Matrix<double, 3, 2, Eigen::RowMajor>;
  Mat32 de_dpb;
  de_dpb << c, s, -s, c, 0.0, 0.0;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Mat32> j(jacobians[0]);
    j = -(u * de_dpb);
  }
  if (jacobians[1] != nullptr) {
    const Eigen::Vector3d de_dtheta_a(-s * dn + c * de, -c * dn - s * de, -1.0);
    Eigen::Map<Eigen::Vector3d> j(jacobians[1]);
    j = u * de_dtheta_a;
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Mat32> j(jacobians[2]);
    j = u * de_dpb;
  }
  if (jacobians[3] != nullptr) {
    Eigen::Map<Eigen::Vector3d> j(jacobians[3]);
    j = u.col(2);
  }
  return true;
}

bool UpperCholesky(const Eigen::Matrix3d& information, Eigen::Matrix3d* upper) {
  if (!information.allFinite()) return false;
  if (!information.isApprox(information.transpose(), 1e-9)) return false;
  const Eigen::LLT<Eigen::Matrix3d> llt(information);
  if (llt.info() != Eigen::Success) return false;
  *upper = llt.matrixU();
  // LLT succeeds on some semi-definite inputs up to rounding; demand a usable condition.
  const double min_diag = upper->diagonal().minCoeff();
  if (!(min_diag > 0.0) || min_diag < 1e-12 * upper->diagonal().maxCoeff()) return false;
  return true;
}

}  // namespace wheelslam::backend
