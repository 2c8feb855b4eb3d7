// From the units' loop constraints to the factors of one stage's graph: each constraint moved
// onto its nearest nodes (a "member"), then the members between the same two nodes fused into
// one factor. Internal to the smoother's stages (graph_stage.cc).
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "backend/constraint_unit.h"
#include "backend/pose_graph.h"
#include "backend/solve_window.h"

namespace wheelslam::backend {

/// One loop constraint of a unit in one stage's graph.
struct LoopMember {
  ConstraintUnit* unit;
  int pair;  ///< index of the constraint in its unit
  int from_node, to_node;
  /// Rejected by the last solve that saw it: it starts outside (taken back when the solution
  /// agrees).
  bool was_rejected;
  int unit_index;   ///< index into the solve's units (and spans)
  int factor = -1;  ///< index of the graph constraint that carries it

  const SnappedConstraint& snapped() const { return unit->snapped[pair]; }
  const common::RelativePoseConstraint& constraint() const { return unit->constraints[pair]; }
};

/// Every constraint of `units` moved onto its nearest nodes of `window`: T_na_nb = T_na_a *
/// T_a_b * T_b_nb, each with its covariance; the constraint's measurement taken `lane_offset_m`
/// of its unit aside and, with `wide`, its cross-track variance grown by share x lane_width^2
/// (the lane stage). The snapped forms are cached in the units. Left out: a constraint whose
/// ends share a node, one with both ends on held nodes (a windowed re-solve; units wholly
/// before the window are skipped unread), and with `skip_rejected` those the last solve
/// rejected.
std::vector<LoopMember> SnapLoopMembers(const std::vector<ConstraintUnit*>& units, bool wide,
                                        bool skip_rejected, double lane_width,
                                        SolveWindow* window);

/// Adds the members to `graph` as loop factors (each member's `factor` set) and returns how
/// many. Members between the same two nodes differ only in their measurement, so one factor
/// with the summed information and the information-weighted mean measurement has the same
/// least-squares cost up to a constant; it carries their count as multiplicity so that the
/// robust treatment acts per member (pose_graph.h). A member that disagrees with its group's
/// mean beyond `rejection_chi2`, or that an earlier solve rejected, stays a factor of its own;
/// without `fuse` every member does.
int AddLoopFactors(bool fuse, double rejection_chi2, std::vector<LoopMember>* members,
                   PoseGraph* graph);

}  // namespace wheelslam::backend
