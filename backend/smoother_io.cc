#include "backend/smoother_io.h"

#include <algorithm>

#include "common/trajectory_io.h"

namespace wheelslam::backend {

void WriteLoopsCsv(std::ostream& out, const std::vector<LoopReport>& loops,
                   const std::vector<common::DrRow>& rows) {
  out << "row,time,matched_row,matched_time,correlation,n_above,refined_matched_row,"
         "refined_correlation,from_row,to_row,residual,weight,rejected\n";
  for (const LoopReport& l : loops) {
    const common::LoopClosure& c = l.closure;
    out << common::Format("%d,%.6f,%d,%.6f,%.12g,%d,%d,%.12g,%d,%d,%.6g,%.6g,%d\n", c.row,
                          rows[c.row].time, c.matched_row, rows[c.matched_row].time, c.correlation,
                          c.n_above, l.matched_row, l.refined_correlation, l.from_row, l.to_row,
                          l.residual, l.weight, l.rejected ? 1 : 0);
  }
}

SolveStatistics SummarizeSolves(const std::vector<SolveReport>& solves) {
  SolveStatistics s;
  s.solves = static_cast<int>(solves.size());
  for (const SolveReport& r : solves) {
    s.iterations += r.iterations;
    s.max_iterations = std::max(s.max_iterations, r.iterations);
    s.not_converged += r.converged ? 0 : 1;
    s.seconds += r.seconds;
    s.max_seconds = std::max(s.max_seconds, r.seconds);
    if (r.final) {
      s.final_seconds = r.seconds;
      s.final_iterations = r.iterations;
      s.num_nodes = r.num_nodes;
      s.num_loops = r.num_loops;
      s.num_rejected = r.num_rejected;
    }
  }
  return s;
}

}  // namespace wheelslam::backend
