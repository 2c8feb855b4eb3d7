// Output helpers for the Smoother's reports (the apps own the files; the columns live here):
// loops.csv (interfaces.md: the closure columns, then the back-end's) and solve statistics for
// summary.json.
#pragma once

#include <ostream>
#include <vector>

#include "backend/smoother.h"
#include "common/dr_types.h"

namespace wheelslam::backend {

/// Header and one line per loop constraint as used in the final solve:
/// row,time,matched_row,matched_time,correlation,n_above (the closure as accepted), then
/// refined_matched_row,refined_correlation,from_row,to_row,residual,weight,rejected.
void WriteLoopsCsv(std::ostream& out, const std::vector<LoopReport>& loops,
                   const std::vector<common::DrRow>& rows);

/// Totals over Smoother::solves() (the re-solves during the run and the final one).
struct SolveStatistics {
  int solves = 0;            ///< all solves, the final one included
  int iterations = 0;        ///< LM iterations, all solves
  int max_iterations = 0;    ///< of one solve
  int not_converged = 0;     ///< solves that hit their iteration cap
  double seconds = 0.0;      ///< wall time of all solves
  double max_seconds = 0.0;  ///< of one solve
  double final_seconds = 0.0;
  int final_iterations = 0;
  int num_nodes = 0;     ///< of the final graph
  int num_loops = 0;     ///< loop constraints in the final graph
  int num_rejected = 0;  ///< of them rejected
};
SolveStatistics SummarizeSolves(const std::vector<SolveReport>& solves);

}  // namespace wheelslam::backend
