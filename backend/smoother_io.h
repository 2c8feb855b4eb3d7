// Output helpers for the Smoother's reports (the apps own the files; the columns live here):
// loops.csv (interfaces.md: the closure columns, then the back-end's), loop_constraints.csv,
// revisits.csv, solves.csv (one line per solve) and the solve statistics of summary.json.
#pragma once

#include <functional>
#include <ostream>
#include <vector>

#include "backend/smoother.h"
#include "common/dr_types.h"

namespace wheelslam::backend {

/// The time of a row as the files print it (a drive's rows, or, localized in a prior map, the
/// map's rows below 0 as well).
using RowTime = std::function<double(int row)>;
/// The times of `rows` (kept by reference).
RowTime TimesOf(const std::vector<common::DrRow>& rows);

/// loops.csv: a header and one line per closure of the final lineage: row,time,matched_row,
/// matched_time,correlation,n_above (interfaces.md: the closure as accepted), then, when the
/// back-end ran (the overload of its reports), its revisit, matched_position (the old pass's
/// fractional row it matches), offset_std_m, located (0/1), status (used | downweighted |
/// rejected | inconsistent | unused), weight, rejected (0/1).
void WriteLoopsCsv(std::ostream& out, const std::vector<ClosureReport>& closures,
                   const RowTime& time);
/// loops.csv without the back-end: the closure columns alone.
void WriteLoopsCsv(std::ostream& out, const std::vector<common::LoopClosure>& closures,
                   const RowTime& time);

/// loop_constraints.csv: one line per loop constraint of the final graph: revisit, from_row,
/// to_row, from_time, to_time, z_along, z_cross, z_heading (pose of to_row in from_row's frame
/// [m, m, rad]), std_along, std_cross, std_heading (the measurement's own stds), share (the
/// constraints of its revisit: the graph carries the shared along/cross error with share x the
/// variance), residual (whitened, after the final solve), weight, rejected.
void WriteLoopConstraintsCsv(std::ostream& out, const std::vector<LoopReport>& loops,
                             const RowTime& time);

/// revisits.csv: a header and one line per revisit of the final lineage (RevisitReport, in
/// revisit order): revisit, first_row, last_row (the new pass's first and last closure),
/// old_first_row, old_last_row (the old pass's fractional rows they match, row - D), closures,
/// offset_rows (D), along_offset_m (D's shift from the particle's own match, along the track),
/// along_std_m (D's std), offset_source (located | pass pair | fallback), roll_correlation,
/// curvature_rms_deg (per row; both empty where the profiles were too short to compare),
/// lane_offset_m, constraints (the revisit's), in_graph, rejected, downweighted (of them in the
/// final graph), weight (mean robust weight, rejected counting 0), max_residual (whitened, at the
/// final solution), status (used | downweighted | rejected | inconsistent | unused), reason.
void WriteRevisitsCsv(std::ostream& out, const std::vector<RevisitReport>& revisits);

/// solves.csv: a header and one line per solve of Smoother::solves(), in order: row (the
/// newest row in the graph), final (0/1: the solve of Finish()), seconds (wall time, graph
/// construction included), iterations (LM), converged (0/1: 0 at the iteration cap), nodes (in
/// the graph), window (of them the nodes the solve could move), loops (loop constraints),
/// loop_factors (the factors carrying them), rejected (loop constraints rejected).
void WriteSolvesCsv(std::ostream& out, const std::vector<SolveReport>& solves);

/// Totals over Smoother::solves() (the re-solves during the run and the final one).
struct SolveStatistics {
  int solves = 0;            ///< all solves, the final one included
  int iterations = 0;        ///< LM iterations, all solves
  int max_iterations = 0;    ///< of one solve
  int not_converged = 0;     ///< solves that hit their iteration cap
  double seconds = 0.0;      ///< wall time of all solves
  double max_seconds = 0.0;  ///< of one solve
  double median_resolve_seconds = 0.0;  ///< of the solves during the run (not the final one)
  double final_seconds = 0.0;
  int final_iterations = 0;
  int num_nodes = 0;     ///< of the final graph
  int num_loops = 0;     ///< loop constraints in the final graph
  int num_rejected = 0;  ///< of them rejected
};
SolveStatistics SummarizeSolves(const std::vector<SolveReport>& solves);

}  // namespace wheelslam::backend
