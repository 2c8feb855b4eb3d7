#include "backend/graph_stage.h"

#include <algorithm>

namespace wheelslam::backend {

void BiasStates::AddTo(const std::vector<double>& start, PoseGraph* graph) const {
  for (double x : start) graph->AddScalar(x);
  if (drift) graph->AddScalarFactor(-1, drift_index, 1.0, drift_std);
  for (int index : more_drift) graph->AddScalarFactor(-1, index, 1.0, drift_std);
  if (drift && hold_drift) graph->SetScalarConsidered(drift_index, true);
  if (scale) {
    graph->AddScalarFactor(-1, scale_index, 1.0, scale_std);
    graph->SetScalarConsidered(scale_index, true);
  }
  for (size_t j = 0; j < jacobians.size(); ++j) {
    const OdometryBiasJacobians& jb = jacobians[j];
    if (drift) {
      graph->CoupleScalar(static_cast<int>(j), factor_drift.empty() ? drift_index : factor_drift[j],
                          jb.heading_rate);
    }
    if (scale) graph->CoupleScalar(static_cast<int>(j), scale_index, jb.scale);
  }
}

GraphStages::GraphStages(StageSetup setup, SolveWindow* window, std::vector<double> scalar_start,
                         bool linear_start)
    : setup_(std::move(setup)),
      window_(window),
      scalar_start_(std::move(scalar_start)),
      linear_start_(linear_start) {}

void GraphStages::Restart(bool linear_start) {
  std::fill(scalar_start_.begin(), scalar_start_.end(), 0.0);
  linear_start_ = linear_start;
}

StageResult GraphStages::Run(bool wide, const std::vector<common::Pose2>& start,
                             std::vector<std::pair<int, int>> covariance_pairs, StageMode mode) {
  const PoseGraphOptions& solve_options = setup_.graph_options;
  PoseGraphOptions options = solve_options;
  options.compute_covariance = solve_options.compute_covariance && !wide;
  // The lane stage only has to say which lane a revisit is nearer: it need not converge as far
  // as the output.
  if (wide) {
    options.function_tolerance =
        std::max(solve_options.function_tolerance, solve_options.intermediate_function_tolerance);
  }
  if (mode != StageMode::kSolve) options.reject_outliers = false;
  if (mode == StageMode::kCovariance) {
    options.max_iterations = 1;
    options.graduated = false;
  }
  StageResult result;
  result.graph = std::make_unique<PoseGraph>(options);
  PoseGraph& graph = *result.graph;
  const int num_nodes = window_->num_nodes();
  for (int j = 0; j < num_nodes; ++j) graph.AddNode(start[j]);
  for (const common::RelativePoseConstraint& c : setup_.odometry_factors) graph.AddConstraint(c);
  if (setup_.bias.any()) setup_.bias.AddTo(scalar_start_, &graph);
  result.members = SnapLoopMembers(setup_.units, wide,
                                   /*skip_rejected=*/mode != StageMode::kSolve,
                                   setup_.lane_width_m, window_);
  // The held nodes the members reach, at the last solution.
  for (int row : window_->held_rows()) graph.SetFixed(graph.AddNode(setup_.held_pose(row)), true);
  result.num_factors =
      AddLoopFactors(setup_.fuse_loops, solve_options.rejection_chi2, &result.members, &graph);
  for (const StageSetup::NodePrior& node_prior : setup_.node_priors) {
    // A start prior: the node in the frame of a fixed node at the start, about the identity.
    const UncertainPose2& start = node_prior.pose;
    if (start.covariance.isZero()) {
      graph.SetFixed(node_prior.node, true);
      continue;
    }
    const int anchor = graph.AddNode(start.pose);
    graph.SetFixed(anchor, true);
    graph.SetFixed(node_prior.node, false);
    common::RelativePoseConstraint prior;
    prior.from = anchor;
    prior.to = node_prior.node;
    prior.information = SymmetricInverse(start.covariance);
    graph.AddConstraint(prior);
  }
  graph.RequestJointCovariances(std::move(covariance_pairs));
  if (linear_start_) graph.InitializeLinear();
  linear_start_ = false;
  result.summary = graph.Solve();
  // The next stage starts from this one's rejections (taken back there when they agree):
  // without them each lane stage re-ran the rejection rounds from the re-solves' set, which was
  // most of the final solve's iterations.
  for (const LoopMember& m : result.members) {
    m.unit->rejected[m.pair] = graph.results()[m.factor].rejected;
  }
  // The next stage starts from this one's biases.
  scalar_start_.assign(graph.scalars().begin(), graph.scalars().begin() + scalar_start_.size());
  return result;
}

}  // namespace wheelslam::backend
