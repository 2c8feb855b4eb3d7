// Pass pairs: the revisits of one new pass over one old pass. The front-end's closures of a pass
// pause where the road's bank says little, so one pair of passes may give several revisits; they
// share what stays the same over the two passes: the lateral offset between the lines the vehicle
// took (a driver keeps a line within the lane for a leg), the DR's heading drift between them,
// and, where the profiles could not locate a revisit's offset, the particle's along-track
// misplacement that the fallback keeps (one campus run: twelve fallback revisits of two pass
// pairs, each 41 m off with a 39 m std, pulled together as one 11 m measurement).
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

/// The revisit units (in the order of their first closure) grouped into pass pairs; every
/// unit's constraints then carry the cross-track variance `cross_track_std_m^2` with the pair's
/// constraint count instead of their own revisit's (ConstraintUnit::cross_share), and the
/// unlocated revisits' along error (RevisitConstraint::along_covariance) with the count of the
/// pair's unlocated constraints (ConstraintUnit::along_share; a located revisit's offset is its
/// own measurement and keeps its own count). So a pass pair weighs as one cross-track (and one
/// fallback along-track) measurement however many revisits it was split into. Units whose
/// shares change have their snapped forms dropped. Returns the number of pass pairs.
int ShareErrorsByPassPair(const std::vector<ConstraintUnit*>& units, double cross_track_std_m);

}  // namespace wheelslam::backend
