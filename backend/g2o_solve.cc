#include <algorithm>

#include "backend/solver_module.h"

namespace wheelslam::backend {

G2oSolution SolveG2oGraph(const G2oGraph& graph, const PoseGraphOptions& options) {
  PoseGraph pose_graph(options);
  for (size_t i = 0; i < graph.poses.size(); ++i) {
    pose_graph.AddNode(graph.poses[i]);
    if (graph.fixed[i]) pose_graph.SetFixed(static_cast<int>(i), true);
  }
  // With FIX lines the file chooses the gauge; otherwise the first node stays fixed.
  const bool any_fixed =
      std::find(graph.fixed.begin(), graph.fixed.end(), true) != graph.fixed.end();
  if (any_fixed && !graph.fixed[0]) pose_graph.SetFixed(0, false);
  for (const auto& edge : graph.edges) pose_graph.AddConstraint(edge);
  G2oSolution solution;
  solution.summary = pose_graph.Solve();
  solution.poses = pose_graph.poses();
  solution.results = pose_graph.results();
  return solution;
}

}  // namespace wheelslam::backend
