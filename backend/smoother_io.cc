// The Smoother's output files and solve statistics (smoother_io.h).
#include "backend/smoother_io.h"

#include <algorithm>

#include "common/angles.h"
#include "common/trajectory_io.h"

namespace wheelslam::backend {

namespace {

constexpr char kClosureColumns[] = "row,time,matched_row,matched_time,correlation,n_above";
constexpr char kBackendColumns[] =
    ",revisit,matched_position,offset_std_m,located,status,weight,rejected";

// A loops.csv line: the closure's columns, then the back-end's word on it (`report`; nullptr when
// the back-end did not run). The correlation has 12 decimals alone and 12 significant digits
// beside the back-end's columns: the two writers this one replaced printed it so, and the files
// stay as they were.
void WriteLoopsLine(std::ostream& out, const common::LoopClosure& c, const ClosureReport* report,
                    const RowTime& time) {
  out << common::Format(report != nullptr ? "%d,%.6f,%d,%.6f,%.12g,%d" : "%d,%.6f,%d,%.6f,%.12f,%d",
                        c.row, time(c.row), c.matched_row, time(c.matched_row),
                        c.correlation, c.n_above);
  if (report != nullptr) {
    const ClosureReport& r = *report;
    out << common::Format(",%d,%.4f,%.4g,%d,%s,%.6g,%d", r.revisit, r.matched_position,
                          r.offset_std_m, r.located ? 1 : 0, r.status.c_str(), r.weight,
                          r.rejected ? 1 : 0);
  }
  out << '\n';
}

}  // namespace

RowTime TimesOf(const std::vector<common::DrRow>& rows) {
  return [&rows](int row) { return rows[row].time; };
}

void WriteLoopsCsv(std::ostream& out, const std::vector<ClosureReport>& closures,
                   const RowTime& time) {
  out << kClosureColumns << kBackendColumns << '\n';
  for (const ClosureReport& r : closures) WriteLoopsLine(out, r.closure, &r, time);
}

void WriteLoopsCsv(std::ostream& out, const std::vector<common::LoopClosure>& closures,
                   const RowTime& time) {
  out << kClosureColumns << '\n';
  for (const common::LoopClosure& c : closures) WriteLoopsLine(out, c, nullptr, time);
}

void WriteLoopConstraintsCsv(std::ostream& out, const std::vector<LoopReport>& loops,
                             const RowTime& time) {
  out << "revisit,from_row,to_row,from_time,to_time,z_along,z_cross,z_heading,std_along,"
         "std_cross,std_heading,share,residual,weight,rejected,lane_offset_m,along_share\n";
  for (const LoopReport& l : loops) {
    out << common::Format("%d,%d,%d,%.6f,%.6f,%.6f,%.6f,%.8f,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%d,%.4g,%d\n",
                          l.revisit, l.from_row, l.to_row, time(l.from_row),
                          time(l.to_row), l.measurement.north, l.measurement.east,
                          l.measurement.heading, l.marginal_std.x(), l.marginal_std.y(),
                          l.marginal_std.z(), l.share, l.residual, l.weight, l.rejected ? 1 : 0,
                          l.lane_offset_m, l.along_share);
  }
}

void WriteRevisitsCsv(std::ostream& out, const std::vector<RevisitReport>& revisits) {
  out << "revisit,first_row,last_row,old_first_row,old_last_row,closures,offset_rows,"
         "along_offset_m,along_std_m,offset_source,roll_correlation,curvature_rms_deg,"
         "lane_offset_m,constraints,in_graph,rejected,downweighted,weight,max_residual,status,"
         "reason\n";
  for (const RevisitReport& r : revisits) {
    out << common::Format("%d,%d,%d,%.2f,%.2f,%d,%.3f,%.3f,%.4g,%s,", r.revisit, r.first_row,
                          r.last_row, r.old_first_row, r.old_last_row, r.num_closures,
                          r.offset_rows, (r.offset_rows - r.particle_offset_rows) * r.row_step_m,
                          r.offset_std_m, r.pair_located ? "pass pair"
                          : r.located    ? "located"
                                         : "fallback");
    if (r.compared) {
      out << common::Format("%.4f,%.4f", r.roll_correlation, common::RadToDeg(r.curvature_rms_rad));
    } else {
      out << ',';
    }
    out << common::Format(",%.4g,%d,%d,%d,%d,%.6g,%.4g,%s,%s\n", r.lane_offset_m,
                          r.num_constraints, r.num_in_graph, r.num_rejected, r.num_downweighted,
                          r.weight, r.max_residual, r.status.c_str(), r.reason.c_str());
  }
}

void WriteSolvesCsv(std::ostream& out, const std::vector<SolveReport>& solves) {
  out << "row,final,seconds,iterations,converged,nodes,window,loops,loop_factors,rejected\n";
  for (const SolveReport& r : solves) {
    out << common::Format("%d,%d,%.9f,%d,%d,%d,%d,%d,%d,%d\n", r.row, r.final ? 1 : 0,
                          r.seconds, r.iterations, r.converged ? 1 : 0, r.num_nodes,
                          r.num_free_nodes, r.num_loops, r.num_loop_factors, r.num_rejected);
  }
}

SolveStatistics SummarizeSolves(const std::vector<SolveReport>& solves) {
  SolveStatistics s;
  s.solves = static_cast<int>(solves.size());
  std::vector<double> resolve_seconds;
  resolve_seconds.reserve(solves.size());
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
    } else {
      resolve_seconds.push_back(r.seconds);
    }
  }
  if (!resolve_seconds.empty()) {  // the middle one, or the mean of the middle two
    const size_t half = resolve_seconds.size() / 2;
    std::nth_element(resolve_seconds.begin(), resolve_seconds.begin() + half, resolve_seconds.end());
    s.median_resolve_seconds = resolve_seconds[half];
    if (resolve_seconds.size() % 2 == 0) {
      const double below = *std::max_element(resolve_seconds.begin(), resolve_seconds.begin() + half);
      s.median_resolve_seconds = 0.5 * (below + s.median_resolve_seconds);
    }
  }
  return s;
}

}  // namespace wheelslam::backend
