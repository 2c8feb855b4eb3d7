// The vehicle's true path: the lap plan expanded into legs on the roads (lane, lateral offset
// per leg, slow wander, random lane changes) joined by generated connectors (U-turns and junction
// turns as cubic Bezier curves that reproduce a circular arc when the geometry allows one),
// sampled densely (about every 5 cm of travel) with the road context the terrain needs.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "simulation/road_geometry.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation {

/// Where on the network a path point lies (what the terrain's road terms need).
struct RoadPlace {
  int road = -1;         ///< road index
  double station = 0.0;  ///< [m] along the reference direction
  double lateral = 0.0;  ///< [m] right of the centre line
  int direction = 1;     ///< +1 forward, -1 reverse
};

/// A stretch of the path: a leg on a road, or a connector between two legs.
struct RoutePiece {
  bool connector = false;
  int leg = 0;  ///< index in plan.legs (connectors: the leg before)
  int lap = 0;
  int road = -1;  ///< legs only
  int direction = 1;
  RoadPlace from, to;  ///< connectors: the road places at both ends (legs: unused)
};

struct PathSample {
  Eigen::Vector2d position;  ///< true position [m] in the network frame
  double heading = 0.0;      ///< true heading [rad], continuous (not wrapped)
  double s = 0.0;            ///< true arc length from the start [m]
  int piece = 0;             ///< index into Route::pieces
  double station = 0.0;      ///< legs: road station [m]; connectors: Bezier parameter in [0, 1]
  double lateral = 0.0;      ///< legs: lateral offset [m]
  double cruise_mps = 0.0;   ///< target speed before curvature and acceleration limits
};

struct Route {
  std::vector<RoutePiece> pieces;
  std::vector<PathSample> samples;
  int lane_changes = 0;
  double length_m() const { return samples.empty() ? 0.0 : samples.back().s; }
};

/// Builds the path. Throws ConfigError naming plan keys for plans that do not drive (legs too far
/// apart, turns tighter than vehicle.min_turn_radius_m, stations off the road).
Route BuildRoute(const Scenario& scenario, const std::vector<RoadGeometry>& roads, uint64_t seed);

/// The lanes of `road` that may be driven in `direction` (+1 / -1), left to right.
std::vector<int> LegalLanes(const RoadOptions& road, int direction);

}  // namespace wheelslam::simulation
