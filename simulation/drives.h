// Multi-drive worlds (`wheelslam simulate --drives N`): one world (the roads and the terrain of
// the scenario) driven N times, every drive with a seed of its own (route draws, timing, every
// Wheel-INS error), its own start and lap plan, and its ground truth in drive 1's frame. Drive 1
// is the scenario itself, unchanged.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "simulation/scenario.h"

namespace wheelslam::simulation {

/// Drive k's simulation seed (k = 1..kMaxDrives): the scenario's own for drive 1, else one drawn
/// from the scenario seed and k, in [1, 2^31 - 1] (so that `--seed` takes it).
uint64_t DriveSeed(uint64_t scenario_seed, int drive);

/// The lap plan of one drive.
struct DrivePlan {
  std::vector<LegOptions> legs;  ///< one lap, in driving order (its start leg first)
  int laps = 1;
  bool reverse = false;  ///< the scenario's legs driven the other way
  int start_leg = 0;     ///< where in the (reversed) legs the drive starts, 0-based
  /// The default reversal was dropped: the reversed lap does not drive with the drive's draws
  /// (DriveScenario).
  bool reverse_dropped = false;
};

/// Drive k of n's plan. By default it starts at leg round((k-1) m / n) of the m legs (a plan of
/// one whole closed road starts (k-1)/n of the road further on instead) and, where k is even and
/// every road of the plan is two-way, drives the plan in reverse (ReverseLegs) before it starts
/// there. The scenario's `drives.K` section (Scenario::drives) overrides any of it: its own legs
/// are driven as written (from their first leg, not reversed) unless it sets start_leg or reverse.
/// `default_reverse` false keeps the legs' direction unless the section reverses them.
DrivePlan PlanOfDrive(const Scenario& scenario, int drive, int drives,
                      bool default_reverse = true);

/// The lap driven the other way: the legs in reverse order, each on the same stretch of road in
/// the other direction (from and to swapped) in the mirrored lane (lane i of L: L-1-i).
std::vector<LegOptions> ReverseLegs(const Scenario& scenario, const std::vector<LegOptions>& legs);

/// Whether every road the legs drive is two-way.
bool TwoWay(const Scenario& scenario, const std::vector<LegOptions>& legs);

/// A leg as the plan.legs phrase that reads back to it ("avenue reverse lane=0 from=37.5").
std::string LegPhrase(const LegOptions& leg);

/// Drive k of n of the world: the scenario with drive k's seed, its plan (PlanOfDrive), the
/// terrain pinned to the scenario's (TerrainSeed) and the truth in drive 1's frame: its origin is
/// the scenario's frame_origin, else `drive1_start`, drive 1's start point in the network frame
/// (SimulationResult::start_position). Drive 1 is the scenario itself. Where the default
/// reversal gives a lap that cannot be driven with the drive's draws (a connector tighter than
/// vehicle.min_turn_radius_m: at a junction between a reverse and a forward leg the lane offset
/// and wander, drawn in the road's frame, change side, which the scenario's own plan may only
/// have tolerated on the outside of the turn), the drive keeps the legs' direction instead, and
/// `plan` (when given) says so.
Scenario DriveScenario(const Scenario& scenario, int drive, int drives,
                       const Eigen::Vector2d& drive1_start, DrivePlan* plan = nullptr);

}  // namespace wheelslam::simulation
