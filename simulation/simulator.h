// wheelslam::simulation::Simulate: a scenario in, a Wheel-INS dead-reckoning sequence and its
// ground truth out. Steps: roads -> route (true path) -> timing -> rows every row_spacing_m of
// MEASURED distance -> terrain roll at each row -> Wheel-INS errors (distance scale, heading
// drift, bias, random walk, jitter; roll errors and the low-pass) -> DR rows.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "common/dr_types.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation {

/// The true state at the time of one DR row (network frame shifted to the start point, or to
/// Scenario::frame_origin).
struct TruthRow {
  double time = 0.0;      ///< [s], equals the DR row's time
  double north = 0.0;     ///< [m] from the start point (or the frame origin)
  double east = 0.0;      ///< [m]
  double heading = 0.0;   ///< [rad] in [-pi, pi], from north towards east
  double bank = 0.0;      ///< [rad] roll of the surface the wheel feels, before any sensor error
  double distance = 0.0;  ///< true distance travelled since the previous row [m] (row 0: 0)
};

struct SimulationResult {
  std::vector<common::DrRow> dr;
  std::vector<TruthRow> truth;
  // What the run drew and measured, for the summary line.
  double distance_scale_error = 0.0;  ///< measured / true - 1
  double true_length_m = 0.0;
  /// The start point in the network frame [m] (the truth's origin unless frame_origin is set).
  Eigen::Vector2d start_position = Eigen::Vector2d::Zero();
  double duration_s = 0.0;
  int stops = 0;
  int lane_changes = 0;
  int laps = 0;
  double lap_length_m = 0.0;  ///< true length of the first lap (with its connectors)
};

/// Told where Simulate is: the stage ("road geometry", "route", "timing", "terrain", "rows") and
/// the fraction of the rows made (0 before the rows, 1 at the end).
using SimulationProgress = std::function<void(const char* stage, double fraction)>;

/// Runs the scenario (validating it first). Throws ConfigError ("key K: ...") for scenarios that
/// cannot be driven; the caller adds the file name.
SimulationResult Simulate(const Scenario& scenario, const SimulationProgress& progress = {});

}  // namespace wheelslam::simulation
