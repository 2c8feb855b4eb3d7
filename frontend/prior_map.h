// A terrain map from earlier drives, for a later drive's filter to start from (localization in a
// prior map): each earlier drive's roll profile laid along its poses in the map's frame (the
// smoothed trajectory of its run, pipeline/prior_map_io.h). The filter renders the cells from it
// as a particle that had driven those poses would have made them (ParticleFilter::SetPriorMap).
#pragma once

#include <vector>

#include "common/pose2.h"

namespace wheelslam::frontend {

/// One earlier drive: a roll and a pose per DR row, in the order driven.
struct PriorDrive {
  std::vector<double> rolls;         ///< the DR rows' roll [rad]
  std::vector<common::Pose2> poses;  ///< the same rows' poses in the map's frame
};

/// The earlier drives a map is made of; cells of an earlier drive come first where two overlap.
struct PriorMap {
  std::vector<PriorDrive> drives;
  /// Rows before the first drive that belong to none (no cell, no sequence): a caller that
  /// numbers rows as the filter does may align the drive's row 0 with its own grid.
  int leading_rows = 0;

  int rows() const {
    int n = leading_rows;
    for (const PriorDrive& d : drives) n += static_cast<int>(d.rolls.size());
    return n;
  }
};

}  // namespace wheelslam::frontend
