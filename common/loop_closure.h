// The types where the front-end (producer of closures) meets the back-end (optimiser).
#pragma once

#include <Eigen/Core>

#include "common/pose2.h"

namespace wheelslam::common {

/// One loop closure accepted by a particle (frontend-reference.md, step 4): at row `row` the
/// particle stood in the cell first mapped at row `matched_row`, heading the same way, and the
/// roll sequences ending at the two rows correlated by `correlation`.
struct LoopClosure {
  int row = 0;
  int matched_row = 0;
  double correlation = 0.0;
  int n_above = 0;
};

/// A relative-pose constraint between two DR rows for the pose graph: the pose of row `to`
/// expressed in the frame of row `from` is `measurement`, with `information` (3x3, order
/// north, east, heading of the relative pose; i.e. along-track, cross-track, heading).
struct RelativePoseConstraint {
  int from = 0;
  int to = 0;
  Pose2 measurement;
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  bool is_loop = false;  ///< loop constraints get the robust treatment; odometry does not
};

}  // namespace wheelslam::common
