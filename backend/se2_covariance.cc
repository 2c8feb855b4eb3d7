#include "backend/se2_covariance.h"

#include <Eigen/Cholesky>

#include <cmath>

namespace wheelslam::backend {

UncertainPose2 ComposeUncertain(const UncertainPose2& a, const UncertainPose2& b) {
  UncertainPose2 out;
  out.pose = common::Compose(a.pose, b.pose);
  const double c = std::cos(a.pose.heading), s = std::sin(a.pose.heading);
  Eigen::Matrix3d ja;
  ja << 1.0, 0.0, -(out.pose.east - a.pose.east), 0.0, 1.0, out.pose.north - a.pose.north, 0.0, 0.0,
      1.0;
  Eigen::Matrix3d jb;
  jb << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  out.covariance = ja * a.covariance * ja.transpose() + jb * b.covariance * jb.transpose();
  return out;
}

UncertainPose2 InverseUncertain(const UncertainPose2& a) {
  UncertainPose2 out;
  out.pose = common::Inverse(a.pose);
  const double c = std::cos(a.pose.heading), s = std::sin(a.pose.heading);
  Eigen::Matrix3d j;
  j << -c, -s, out.pose.east, s, -c, -out.pose.north, 0.0, 0.0, -1.0;
  out.covariance = j * a.covariance * j.transpose();
  return out;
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
