// Test helper: the statistics evaluation/sim_statistics.py reports, computed in C++ on a
// simulation result (roll mean/std, autocorrelation lags, revisit pairs from the ground truth,
// lap-to-lap roll difference, DR position error at revisits as % of the distance between them).
#pragma once

#include <vector>

#include "common/dr_types.h"
#include "simulation/simulator.h"

namespace wheelslam::simulation::testing {

struct RollStatistics {
  double mean_deg = 0.0, std_deg = 0.0;
  double lag_09_m = 0.0, lag_05_m = 0.0, lag_1e_m = 0.0;  ///< where the ACF falls below
};
RollStatistics ComputeRollStatistics(const std::vector<common::DrRow>& rows);

/// Reference dead reckoning of the rows (north, east, unwrapped heading per row).
struct DeadReckoning {
  std::vector<double> north, east, heading;
};
DeadReckoning Integrate(const std::vector<common::DrRow>& rows);

struct RevisitStatistics {
  int pairs = 0;
  double lap_diff_std_deg = 0.0;  ///< std of roll(j) - roll(i) over revisit pairs
  double error_median_pct = 0.0;  ///< DR error at revisits / distance between visits
  double error_p95_pct = 0.0;
  double heading_drift_deg_per_100m = 0.0;  ///< median of heading error growth per distance
};
/// Revisits: for each row j, the nearest row i on the most recent earlier pass within 1.5 m,
/// more than 60 s older, heading within 30 deg (as sim_statistics.py does with ground truth).
RevisitStatistics ComputeRevisitStatistics(const SimulationResult& result);

}  // namespace wheelslam::simulation::testing
