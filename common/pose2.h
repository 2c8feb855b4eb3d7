// SE(2) pose in the local navigation frame: x = north, y = east, heading from north towards east.
#pragma once

#include <cmath>

#include "common/angles.h"

namespace wheelslam::common {

/// T_world_body: position of the body in the world frame [m] and its heading [rad].
struct Pose2 {
  double north = 0.0;
  double east = 0.0;
  double heading = 0.0;
};

/// a * b: b expressed in a's frame, returned in the world frame.
inline Pose2 Compose(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.heading), s = std::sin(a.heading);
  return {a.north + c * b.north - s * b.east, a.east + s * b.north + c * b.east,
          WrapAngle(a.heading + b.heading)};
}

inline Pose2 Inverse(const Pose2& a) {
  const double c = std::cos(a.heading), s = std::sin(a.heading);
  return {-(c * a.north + s * a.east), -(-s * a.north + c * a.east), WrapAngle(-a.heading)};
}

/// a^-1 * b: the pose of b in a's frame.
inline Pose2 Between(const Pose2& a, const Pose2& b) {
  const double c = std::cos(a.heading), s = std::sin(a.heading);
  const double dn = b.north - a.north, de = b.east - a.east;
  return {c * dn + s * de, -s * dn + c * de, WrapAngle(b.heading - a.heading)};
}

}  // namespace wheelslam::common
