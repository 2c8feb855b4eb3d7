// The reference dead reckoning of the DR rows (frontend-reference.md): the Wheel-INS baseline.
#pragma once

#include <vector>

#include "common/dr_types.h"
#include "common/portable_math.h"
#include "common/pose2.h"

namespace wheelslam::common {

/// One DR step: phi = wrap(h + dphi/2); north += d cos(phi); east += d sin(phi); h = wrap(h + dphi).
inline void DeadReckoningStep(double distance, double heading_increment, Pose2* pose) {
  const double phi = WrapOnce(pose->heading + 0.5 * heading_increment);
  double sin_phi, cos_phi;
  PortableSinCos(phi, &sin_phi, &cos_phi);
  pose->north += distance * cos_phi;
  pose->east += distance * sin_phi;
  pose->heading = WrapOnce(pose->heading + heading_increment);
}

/// Poses of rows 0..num_rows-1: row 0 at the origin with `initial_heading_rad`; row 0's own
/// increments are never applied.
inline std::vector<Pose2> IntegrateDeadReckoning(const std::vector<DrRow>& rows, size_t num_rows,
                                                 double initial_heading_rad) {
  std::vector<Pose2> poses;
  poses.reserve(num_rows);
  Pose2 pose{0.0, 0.0, WrapAngle(initial_heading_rad)};
  for (size_t i = 0; i < num_rows && i < rows.size(); ++i) {
    if (i > 0) DeadReckoningStep(rows[i].distance, rows[i].heading_increment, &pose);
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace wheelslam::common
