#pragma once
// An initial guess for a planar pose graph that does not depend on the dead reckoning's drift:
// headings first, then positions, each a linear least-squares problem (after LAGO, Carlone,
// Aragues, Castellanos and Bona, "A fast and accurate approximation for planar pose graph
// optimization", IJRR 2014; GTSAM's lago::initialize).
//
// Why: Gauss-Newton on SE(2) is non-convex only through the headings. From a guess whose
// heading has drifted by tens of degrees (125 km of campus laps: DR 366 m RMSE) a batch solve of
// the same constraints converges to another minimum than the one reached by following the
// drive (130 m apart, 64 m RMSE against 12 m). With the headings solved linearly first (each
// relative heading unwrapped by the guess's own turning between its nodes, which is right
// while that guess drifts by less than half a turn between them), the positions given the
// headings are linear too, and the non-linear solve starts next to the minimum.

#include <vector>

#include "common/pose2.h"
#include "common/loop_closure.h"

namespace wheelslam::backend {

/// The linear approximation of the graph's minimum. `initial` gives one pose per node (the
/// fixed nodes keep theirs; the others' headings only unwrap the constraints' relative
/// headings); `constraints` with `use[k]` false are left out (e.g. loops rejected before).
/// The nodes reached by no used constraint from a fixed node keep their initial pose. Each
/// constraint's weights are its information's heading entry (headings) and its translation
/// block rotated by the solved heading of its `from` node (positions); the heading-translation
/// correlation is dropped (the approximation LAGO makes).
std::vector<common::Pose2> LinearInitialization(
    const std::vector<common::Pose2>& initial, const std::vector<bool>& fixed,
    const std::vector<common::RelativePoseConstraint>& constraints, const std::vector<bool>& use);

}  // namespace wheelslam::backend
