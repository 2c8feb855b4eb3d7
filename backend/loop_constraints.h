// From a loop closure to pose-graph constraints ("From closure to constraint").
//
// A closure (row i, matched row k) says the vehicle at row i stood in the grid cell first
// entered at row k, heading the same way, and that the roll profiles of the L rows ending at i
// and at k correlate. Cell membership fixes the along-track alignment only to a cell (1.5 m) and
// whatever drift the particle carries; the roll profile fixes it to a fraction of a row:
//  1. Refinement: k' = the row within k +- max_lag_rows that maximises the Pearson correlation of
//     roll[i-L+1 .. i] and roll[k'-L+1 .. k']; a parabola through the correlation at k'-1, k',
//     k'+1 gives a fractional offset f in [-0.5, 0.5] (row i lies f rows past row k').
//  2. Constraint: row i in the frame of row k' is (along = f * step, cross = 0, heading = 0): the
//     same road in the same direction. Covariance diag(along^2, cross^2, heading^2): along-track
//     from the row spacing and the correlation peak, cross-track from the lane width and the cell
//     size (the vehicle may drive anywhere in its lane), heading from the road's straightness.
//  3. Pairs: the matched profiles are L rows long, so the same alignment holds for the row pairs
//     (k' - m, i - m) for m = 0, s, 2s, ... (`pairs` of them, spacing s): constraints spread along
//     the matched 50 m also fix the relative heading. They share one alignment hypothesis, so
//     each gets 1 / pairs of the information (`split_information`) and together they weigh as
//     much as one.
#pragma once

#include <vector>

#include "common/angles.h"
#include "common/dr_types.h"
#include "common/loop_closure.h"

namespace wheelslam::backend {

struct ConstraintModelOptions {
  /// Rows of roll compared, L (>= 3); use the front-end's frontend.loop.sequence_length.
  int sequence_length = 100;
  /// Search the matched row within +- this many rows (>= 0; 0, the default, disables the
  /// refinement: on Seq. 1 the roll correlation is too flat along the track to locate the
  /// match, and any lag made the smoothed laps less consistent,
  /// docs/experiments/backend-closure-model.md).
  int max_lag_rows = 0;
  /// Interpolate the correlation peak for a fractional offset.
  bool subsample = true;
  /// Row pairs per closure across the matched sequences (>= 1).
  int pairs = 2;
  /// Rows between consecutive pairs (>= 1); (pairs - 1) * spacing must be < sequence_length.
  int pair_spacing_rows = 90;
  /// Stds of the relative pose (> 0). Along-track: two points in one 1.5 m cell differ by
  /// 1.5 / sqrt(6) = 0.61 m (uniform in the cell); cross-track: that and +-0.4 m of lateral
  /// position in one lane; heading: 2 deg of road straightness and steering.
  double along_track_std_m = 0.6;
  double cross_track_std_m = 0.75;
  double heading_std_rad = common::DegToRad(2.0);
  /// Give each pair 1 / pairs of the information (they share one alignment).
  bool split_information = true;
};

/// A closure after the lag refinement.
struct RefinedClosure {
  common::LoopClosure closure;
  int matched_row = 0;       ///< k' (the refined matched row)
  double fraction = 0.0;     ///< f: row i lies f rows past row k' (|f| <= 0.5)
  double correlation = 0.0;  ///< Pearson correlation at k' (NaN if undefined)
};

/// Pearson correlation of rows[a-L+1 .. a] and rows[b-L+1 .. b] (roll); NaN when either
/// sequence is flat (std below 1e-10 rad) or reaches before row 0.
double RollCorrelation(const std::vector<common::DrRow>& rows, int a, int b, int length);

/// Step 1 above. Rows searched stay in [L - 1, i - 1].
RefinedClosure RefineClosure(const common::LoopClosure& closure,
                             const std::vector<common::DrRow>& rows,
                             const ConstraintModelOptions& options);

/// Steps 2 and 3: constraints between rows, `from` the older row (k' - m), `to` the newer
/// (i - m), is_loop set. Pairs that would reach before row 0 are left out.
std::vector<common::RelativePoseConstraint> ClosureConstraints(
    const RefinedClosure& refined, const std::vector<common::DrRow>& rows,
    const ConstraintModelOptions& options);

}  // namespace wheelslam::backend
