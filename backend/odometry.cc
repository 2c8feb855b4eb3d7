#include "backend/odometry.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"
#include "common/dead_reckoning.h"

namespace wheelslam::backend {

std::vector<common::Pose2> DeadReckon(const std::vector<common::DrRow>& rows, int num_rows,
                                      double initial_heading_rad) {
  return common::IntegrateDeadReckoning(rows, static_cast<size_t>(std::max(num_rows, 0)),
                                        initial_heading_rad);
}

UncertainPose2 RowIncrement(const common::DrRow& row, const OdometryNoise& noise) {
  const double half = 0.5 * row.heading_increment;
  const double c = std::cos(half), s = std::sin(half);
  UncertainPose2 inc;
  inc.pose = {row.distance * c, row.distance * s, row.heading_increment};
  const double sd = std::max(noise.distance_std_ratio * row.distance, noise.min_distance_std_m);
  const double sh = std::max(noise.heading_increment_std_rad, noise.min_heading_increment_std_rad);
  const double vd = sd * sd, vl = noise.lateral_std_m * noise.lateral_std_m;
  const double vh = sh * sh;
  inc.covariance << c * c * vd, c * s * vd, 0.0, c * s * vd, s * s * vd + vl, 0.0, 0.0, 0.0, vh;
  return inc;
}

UncertainPose2 ChainIncrements(const std::vector<UncertainPose2>& increments, int from, int to) {
  UncertainPose2 chain;
  for (int i = from + 1; i <= to; ++i) chain = ComposeUncertain(chain, increments[i]);
  return chain;
}

OdometryBiasJacobians ChainBiasJacobians(const std::vector<common::DrRow>& rows, int from,
                                         int to) {
  // In from's frame: theta after each row, phi its midpoint angle; p += d (cos phi, sin phi).
  // A bias b turns every later row by -b times the distance travelled before its midpoint, so
  // dphi/db = -(D + d / 2) with D the distance before the row; s shrinks every step by d s.
  OdometryBiasJacobians j;
  double theta = 0.0;
  for (int i = from + 1; i <= to; ++i) {
    const double d = rows[i].distance;
    const double phi = theta + 0.5 * rows[i].heading_increment;
    const double c = std::cos(phi), s = std::sin(phi);
    const double dphi_db = -(j.length + 0.5 * d);
    j.heading_rate.x() += -d * s * dphi_db;
    j.heading_rate.y() += d * c * dphi_db;
    j.scale.x() -= d * c;
    j.scale.y() -= d * s;
    theta += rows[i].heading_increment;
    j.length += d;
  }
  j.heading_rate.z() = -j.length;
  return j;
}

UncertainPose2 RelativeOdometry(const std::vector<UncertainPose2>& increments, int from, int to) {
  if (from <= to) return ChainIncrements(increments, from, to);
  return InverseUncertain(ChainIncrements(increments, to, from));
}

}  // namespace wheelslam::backend
