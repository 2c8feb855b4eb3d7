#include "backend/trajectory_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/angles.h"

namespace wheelslam::backend {

common::Pose2 AlignSE2(const std::vector<common::Pose2>& estimate,
                       const std::vector<common::Pose2>& truth) {
  if (estimate.size() != truth.size() || estimate.empty()) {
    throw std::invalid_argument("AlignSE2: trajectories differ in length or are empty");
  }
  const double n = static_cast<double>(estimate.size());
  double me_n = 0, me_e = 0, mt_n = 0, mt_e = 0;
  for (size_t i = 0; i < estimate.size(); ++i) {
    me_n += estimate[i].north, me_e += estimate[i].east;
    mt_n += truth[i].north, mt_e += truth[i].east;
  }
  me_n /= n, me_e /= n, mt_n /= n, mt_e /= n;
  // Rotation angle maximising sum q_i . R p_i (centred): atan2(sum p x q, sum p . q).
  double dot = 0, cross = 0;
  for (size_t i = 0; i < estimate.size(); ++i) {
    const double pn = estimate[i].north - me_n, pe = estimate[i].east - me_e;
    const double qn = truth[i].north - mt_n, qe = truth[i].east - mt_e;
    dot += pn * qn + pe * qe;
    cross += pn * qe - pe * qn;
  }
  const double angle = std::atan2(cross, dot);
  const double c = std::cos(angle), s = std::sin(angle);
  return {mt_n - (c * me_n - s * me_e), mt_e - (s * me_n + c * me_e), angle};
}

TrajectoryError CompareTrajectories(const std::vector<common::Pose2>& estimate,
                                    const std::vector<common::Pose2>& truth,
                                    const common::Pose2& alignment) {
  if (estimate.size() != truth.size() || estimate.empty()) {
    throw std::invalid_argument("CompareTrajectories: trajectories differ in length or are empty");
  }
  TrajectoryError error;
  double sum_p = 0, sum_h = 0;
  for (size_t i = 0; i < estimate.size(); ++i) {
    const common::Pose2 p = common::Compose(alignment, estimate[i]);
    const double d2 = (p.north - truth[i].north) * (p.north - truth[i].north) +
                      (p.east - truth[i].east) * (p.east - truth[i].east);
    const double dh = common::WrapAngle(p.heading - truth[i].heading);
    sum_p += d2;
    sum_h += dh * dh;
    error.position_max = std::max(error.position_max, std::sqrt(d2));
  }
  error.position_rmse = std::sqrt(sum_p / estimate.size());
  error.heading_rmse = std::sqrt(sum_h / estimate.size());
  return error;
}

}  // namespace wheelslam::backend
