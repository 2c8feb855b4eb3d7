// The lane stage of the final solve (the revisit model): a revisit may have driven another lane
// than the pass it matched, its true cross-track offset then +-lane_width_m, which the roll
// cannot tell. A first, wide stage solves with that much more cross-track variance on every
// revisit constraint (no revisit can bend the graph sideways); each revisit then takes the lane
// offset its constraints' cross-track residuals favour against the prior odds (max-mixture,
// Olson and Agarwal, RSS 2012), weighed by the wide solution's uncertainty of that offset, and
// the graph is solved again with the chosen offsets. Then (verify) the choice is made again at
// the solution: a revisit taken a lane aside whose constraints the graph, solved with that lane,
// still leaves nearer its own lane goes back to it, and the graph is solved again (at most three
// rounds). During the run every revisit is taken in its own lane. Internal to the smoother.
#pragma once

#include <vector>

#include "backend/graph_stage.h"

namespace wheelslam::backend {

/// From RevisitModelOptions (lane_width_m, lane_change_probability, verify_lanes).
struct LaneOptions {
  double lane_width_m;             ///< a neighbouring lane's cross-track offset [m], > 0
  double lane_change_probability;  ///< prior probability of a revisit in another lane
  bool verify;                     ///< make the choice again at the solution
};

/// Runs the wide stage from `initial`, chooses each unit's lane offset (ConstraintUnit::
/// lane_offset_m), runs the output stage with them and verifies the choice. Returns the last
/// stage, its graph solved.
StageResult SolveWithLanes(const LaneOptions& options, const std::vector<common::Pose2>& initial,
                           GraphStages* stages);

}  // namespace wheelslam::backend
