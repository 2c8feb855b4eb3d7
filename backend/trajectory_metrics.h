// Accuracy of an estimated trajectory against ground truth: position and heading RMSE, raw (in
// the frame both share, e.g. with the first pose fixed at the same place) and after the
// least-squares rigid SE(2) alignment of the estimate onto the truth (Horn/Umeyama without scale).
#pragma once

#include <vector>

#include "common/pose2.h"

namespace wheelslam::backend {

struct TrajectoryError {
  double position_rmse = 0.0;  ///< sqrt(mean |p_est - p_true|^2) [m]
  double heading_rmse = 0.0;   ///< sqrt(mean wrap(h_est - h_true)^2) [rad]
  double position_max = 0.0;   ///< [m]
};

/// The rigid transform T (rotation + translation) minimising sum |T p_est - p_true|^2.
common::Pose2 AlignSE2(const std::vector<common::Pose2>& estimate,
                       const std::vector<common::Pose2>& truth);

/// Error of `estimate` against `truth` (same length), after applying `alignment` to the estimate.
TrajectoryError CompareTrajectories(const std::vector<common::Pose2>& estimate,
                                    const std::vector<common::Pose2>& truth,
                                    const common::Pose2& alignment = {});

}  // namespace wheelslam::backend
