// One solve of the smoother's graph, built and solved in stages that share its window, odometry,
// bias states and loop units: the output stage, the lane stage's wide stage and covariance
// stage, the batch check's fixed-set stage. Each stage builds a new graph from a start and
// solves it; the next stage starts from its rejections and bias states. Internal to the
// smoother (smoother.cc).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "backend/constraint_unit.h"
#include "backend/loop_factors.h"
#include "backend/odometry.h"
#include "backend/pose_graph.h"
#include "backend/solve_window.h"

namespace wheelslam::backend {

/// Wheel-INS's correlated errors as scalar states of the graph (BackendOptions): the constant
/// heading-rate bias c [rad/m] (`drift`) and the distance scale error s (`scale`, considered:
/// held at 0, only its prior counts in covariances). Each odometry factor is coupled to them
/// through its bias Jacobians.
struct BiasStates {
  bool drift = false, scale = false;
  int drift_index = -1, scale_index = -1;  ///< scalar indices in the graph
  double drift_std = 0.0, scale_std = 0.0;  ///< their zero-mean prior stds
  bool hold_drift = false;  ///< a windowed re-solve holds c at the last solution
  std::vector<OdometryBiasJacobians> jacobians;  ///< one per odometry factor
  /// A joint solve of several drives (Smoother::SetJointMap): each drive's own c. `more_drift`:
  /// the scalar indices of the other drives' c (each with the same prior); `factor_drift`: per
  /// odometry factor the index of its drive's c. Empty: every factor's is drift_index.
  std::vector<int> more_drift, factor_drift;
  bool any() const { return drift || scale; }
  /// The states at `start`, their priors and their couplings to the odometry factors.
  void AddTo(const std::vector<double>& start, PoseGraph* graph) const;
};

/// What the stages of one solve share.
struct StageSetup {
  PoseGraphOptions graph_options;  ///< of this solve (the final one's or a re-solve's)
  std::vector<common::RelativePoseConstraint> odometry_factors;  ///< between consecutive nodes
  BiasStates bias;
  std::vector<ConstraintUnit*> units;
  bool fuse_loops = true;     ///< fusion's consistency gate: graph_options.rejection_chi2
  double lane_width_m = 0.0;  ///< the wide stage's cross-track widening
  std::function<common::Pose2(int row)> held_pose;  ///< a held node's pose at the last solution
  /// Priors on window nodes: a drive localized in a prior map (Smoother::SetPriorMap), its start
  /// and covariance on node 0 of a solve that frees it (node 0 is then free; the map's held nodes
  /// and this prior fix the gauge); in a joint solve (Smoother::SetJointMap) each later drive's
  /// start on its first node. A zero covariance holds the node (at its start pose).
  struct NodePrior {
    int node = 0;
    UncertainPose2 pose;
  };
  std::vector<NodePrior> node_priors;
};

/// kSolve: the robust schedule with rejection rounds; kFixedSet: the loops rejected so far are
/// left out and no rejection round runs (the set is the last stage's); kCovariance: the same
/// with one iteration, for the joint covariances at the start.
enum class StageMode { kSolve, kFixedSet, kCovariance };

/// What a stage built and what its solve gave.
struct StageResult {
  std::unique_ptr<PoseGraph> graph;  ///< solved
  std::vector<LoopMember> members;   ///< the loop constraints in it (LoopMember::factor)
  PoseGraphSummary summary;
  int num_factors = 0;  ///< loop factors of the graph (members fused per node pair)
};

class GraphStages {
 public:
  /// `scalar_start`: the bias states' start (the last solution's); `linear_start`: the first
  /// stage starts from the graph's linear approximation instead of its start poses.
  GraphStages(StageSetup setup, SolveWindow* window, std::vector<double> scalar_start,
              bool linear_start);

  /// Builds a graph from `start` (one pose per window node), solves it and returns it; `wide`:
  /// the lane stage's inflated cross-track variance; `covariance_pairs`: node pairs whose joint
  /// covariances to compute.
  StageResult Run(bool wide, const std::vector<common::Pose2>& start,
                  std::vector<std::pair<int, int>> covariance_pairs,
                  StageMode mode = StageMode::kSolve);
  /// The next stage starts again from scratch: the bias states from 0, and from the linear
  /// approximation when `linear_start`.
  void Restart(bool linear_start);
  /// The later stages compute no covariances.
  void DisableCovariances() { setup_.graph_options.compute_covariance = false; }

  const StageSetup& setup() const { return setup_; }
  /// The loop units, whose lane offsets the lane stage sets.
  const std::vector<ConstraintUnit*>& units() { return setup_.units; }
  const SolveWindow& window() const { return *window_; }

 private:
  StageSetup setup_;
  SolveWindow* window_;
  std::vector<double> scalar_start_;
  bool linear_start_;
};

}  // namespace wheelslam::backend
