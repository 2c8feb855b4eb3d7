// The unit of loop constraints the smoother keeps between solves: the constraints of one revisit
// (the revisit model) or of one closure (the closure model), each with its form snapped onto the
// graph's nodes and the verdict of the last solve that saw it. Internal to the back-end
// (smoother.cc and its stages: loop_factors.h, lane_stage.h).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <utility>
#include <vector>

#include "backend/loop_constraints.h"
#include "backend/revisit_model.h"
#include "common/loop_closure.h"
#include "common/pose2.h"

namespace wheelslam::backend {

/// A row constraint moved onto its nearest nodes (cached while those nodes, its lane offset and
/// the stage's cross-track widening stay the same).
struct SnappedConstraint {
  int from_node_row = -1, to_node_row = -1;
  double lane_offset_m = 0.0;  ///< the lane offset and stage it was snapped with
  bool wide = false;
  common::Pose2 measurement;
  Eigen::Matrix3d information;
};

struct ConstraintUnit {
  RefinedClosure refined;   ///< closure model only
  RevisitEstimate revisit;  ///< revisit model only
  std::vector<common::RelativePoseConstraint> constraints;  ///< between rows
  std::vector<SnappedConstraint> snapped;                   ///< one per constraint
  /// Per constraint: the last solve that saw it rejected it. It starts the next solve outside
  /// the graph and comes back in when the solution agrees with it.
  std::vector<bool> rejected;
  /// Cross-track offset of the lane this revisit is taken in (final solve, 0 or +-lane width).
  double lane_offset_m = 0.0;
  /// The newest row any of its constraints touches (-1: none): a windowed re-solve skips units
  /// wholly before its window without looking at their constraints.
  int max_row = -1;
  bool in_use = false;  ///< a span of the current lineage uses it (revisit model)

  /// max_row from the constraints.
  void SetMaxRow() {
    max_row = -1;
    for (const common::RelativePoseConstraint& c : constraints) {
      max_row = std::max({max_row, c.from, c.to});
    }
  }
  /// Takes a revisit estimate (the revisit model): its constraints (none when it is
  /// inconsistent), none of them snapped or rejected yet, the along error carried with their
  /// own count.
  void SetRevisit(RevisitEstimate estimate) {
    revisit = std::move(estimate);
    constraints.clear();
    if (!revisit.inconsistent) {
      for (const RevisitConstraint& rc : revisit.constraints) constraints.push_back(rc.constraint);
    }
    snapped.assign(constraints.size(), SnappedConstraint{});
    rejected.assign(constraints.size(), false);
    along_share = 0;
    SetMaxRow();
  }
  /// Drops the snapped forms (the odometry or the information they were made from changed):
  /// the next stage snaps every constraint again.
  void ForgetSnapped() {
    for (SnappedConstraint& s : snapped) s.from_node_row = -1;
  }
  /// The constraint count the along error of an unlocated revisit is carried with: its pass
  /// pair's unlocated constraints (pass_pairs.h; 0: its own count, as estimated).
  int along_share = 0;
};

}  // namespace wheelslam::backend
