// Pass pairs: the revisits of one new pass over one old pass. The front-end's closures of a pass
// pause where the road's bank says little, so one pair of passes may give several revisits; they
// share the DR's heading drift between the two passes (odometry_calibration.h counts pass pairs)
// and, where the profiles could not locate a revisit's offset, the particle's along-track
// misplacement that its fallback keeps (one campus run: twelve fallback revisits of two pass
// pairs, each 41 m off with a 39 m std, had pulled as one 11 m measurement). The lateral offset
// between the two lines is shared too on the simulator, not on the real Seq. 1
// (docs/experiments/backend-pass-pairs.md): each revisit keeps its own cross-track share.
#pragma once

#include <vector>

#include "backend/constraint_unit.h"

namespace wheelslam::backend {

/// A revisit further than this after the last revisit of a pass pair starts a new pair [rows]
/// (200 m at 0.5 m per row: a pause in the closures, not a new lap).
constexpr int kPassPairGapRows = 400;

/// Whether a revisit starting at `row` with offset `offset_rows` (new row - old row) continues
/// the pass pair whose last revisit ended at `pair_last_row` with offset `pair_offset_rows`: at
/// most kPassPairGapRows later, the offsets within +-2 % (at least 12 rows).
bool ContinuesPassPair(int row, double offset_rows, int pair_last_row, double pair_offset_rows);

/// The revisit units (in the order of their first closure) grouped into pass pairs; the
/// unlocated revisits' constraints then carry their along error
/// (RevisitConstraint::along_covariance) with the count of the pair's unlocated constraints
/// instead of their own revisit's (ConstraintUnit::along_share; a located revisit's offset is
/// its own measurement and keeps its own count): a pass pair's fallbacks weigh as one along-track
/// measurement however many revisits they were split into. Units whose share changes have their
/// snapped forms dropped. `drive_starts` (RevisitModelOptions::prior_map_starts): a pass pair
/// never spans two drives. Returns the number of pass pairs.
int ShareFallbackAlongErrors(const std::vector<ConstraintUnit*>& units,
                             const std::vector<int>& drive_starts = {});

/// Final solve: the revisits of one pass pair were found by one particle, whose along-track
/// misplacement between the two passes (the closures' offset against the true one) they share.
/// Where a pair's revisit was not located (or its best offset failed the consistency gates) the
/// true offset may lie beyond its own search window (one campus run: the particle 83 rows off,
/// the window +-80). The pair's revisits' profile likelihoods, summed over one correction
/// delta of their median offsets within a window kPairSearchFactor times as wide, locate delta
/// where none alone could (a wrong minimum of one revisit rarely coincides with the others'),
/// and each such revisit is searched again within +-min_lag_rows of its median + delta; it is
/// taken where it is located and consistent there. `units[u]` is the unit of `spans[u]`.
/// Returns the number of revisits taken.
int SearchPassPairs(const std::vector<common::LoopClosure>& closures,
                    const std::vector<RevisitSpan>& spans, const std::vector<common::DrRow>& rows,
                    const RevisitModelOptions& options, const std::vector<ConstraintUnit*>& units);

/// The pass pair's search window is this many times max_lag_rows (within +-lag_fraction of the
/// offset). Measured on the simulated scenarios and Seq. 1
/// (docs/experiments/backend-pass-pairs.md).
constexpr int kPairSearchFactor = 2;

}  // namespace wheelslam::backend
