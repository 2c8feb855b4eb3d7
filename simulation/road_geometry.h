// The centre line of a road: its polyline with every interior corner (every corner of a closed
// road) rounded by a circular arc, as a chain of lines and arcs parametrised by station [m].
// Frame: x = north, y = east; heading from north towards east; curvature > 0 turns right.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "simulation/scenario.h"

namespace wheelslam::simulation {

/// Unit vector along heading `psi` and the unit vector to its right.
inline Eigen::Vector2d Forward(double psi) { return {std::cos(psi), std::sin(psi)}; }
inline Eigen::Vector2d Right(double psi) { return {-std::sin(psi), std::cos(psi)}; }

struct CentreLinePoint {
  Eigen::Vector2d position;
  double heading = 0.0;    ///< [rad], continuous along the road
  double curvature = 0.0;  ///< [1/m], > 0 turning right
};

class RoadGeometry {
 public:
  /// Builds the line-and-arc chain. Throws ConfigError (naming network.roads.NAME keys) when a
  /// rounded corner is tighter than the outermost lane can follow.
  explicit RoadGeometry(const RoadOptions& road);

  double length() const { return length_; }
  bool closed() const { return closed_; }
  /// The point at `station` (clamped to [0, length] on open roads, wrapped on closed ones).
  CentreLinePoint At(double station) const;
  /// Lateral position of the centre of lane `lane` [m], + = right.
  double LaneCentre(int lane) const { return (lane - 0.5 * (lanes_ - 1)) * lane_width_; }
  double WrapStation(double station) const;

 private:
  struct Piece {
    Eigen::Vector2d start;
    double heading = 0.0;
    double curvature = 0.0;
    double station = 0.0;
    double length = 0.0;
  };
  std::vector<Piece> pieces_;
  double length_ = 0.0;
  bool closed_ = false;
  int lanes_ = 1;
  double lane_width_ = 3.5;
};

}  // namespace wheelslam::simulation
