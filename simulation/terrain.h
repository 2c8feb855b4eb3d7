// The road surface as the wheel feels it (TerrainOptions):
//   roll = (crown roll + cross-fall profile) * side of the crown   (fixed-amplitude harmonics)
//        + superelevation (curves banked towards their inside)
//        + direction * lane profile                              (fixed-amplitude harmonics)
//        + world bank field projected on the vehicle's right.
// The roll thus depends on the position and on the direction of travel: the same road driven the
// other way, in the other carriageway, shares the cross-fall (both fall away from the crown) but
// reads the lane irregularities and the bends' banking with the opposite sign.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "simulation/random_field.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation {

/// The seed of the scenario's terrain: terrain.seed, or derived from the simulation seed when it
/// is 0 (the default). Every drive of one world uses the same (simulation/drives.h).
uint64_t TerrainSeed(const Scenario& scenario);

class Terrain {
 public:
  /// `seed` fixes the whole surface (see TerrainOptions::seed).
  Terrain(const Scenario& scenario, const std::vector<RoadGeometry>& roads, uint64_t seed);

  /// World field: the lateral-slope vector field at `p` projected on the right of heading `psi`
  /// [rad]; negated when psi turns by pi.
  double World(const Eigen::Vector2d& p, double psi) const;
  /// Road terms at a place on a road: cross-fall, superelevation and the lane profile.
  double RoadTerms(const RoadPlace& place) const;
  /// The roll at a sample of the route (connectors blend the road terms of their two ends).
  double Roll(const Route& route, const PathSample& sample) const;

 private:
  double Superelevation(const RoadPlace& place) const;

  const Scenario& scenario_;
  const std::vector<RoadGeometry>& roads_;
  RandomField2d north_, east_;
  std::vector<HarmonicProfile> crossfall_profiles_;          // per road
  std::vector<std::vector<HarmonicProfile>> lane_profiles_;  // per road, per lane
};

}  // namespace wheelslam::simulation
