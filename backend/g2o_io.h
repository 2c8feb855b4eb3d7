// Reading and writing 2D pose graphs in the g2o text format:
//   VERTEX_SE2 id x y theta
//   EDGE_SE2 from to dx dy dtheta I11 I12 I13 I22 I23 I33   (upper triangle of the information)
// x and y map to Pose2's north and east. Every read is checked: a malformed line, an unknown tag,
// a duplicate or unknown vertex id, or an information matrix that is not symmetric positive
// definite is a common::DataError naming file and line. Comment lines (#) and blank lines are
// skipped; FIX lines fix a vertex.
#pragma once

#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "backend/pose_graph.h"
#include "common/loop_closure.h"
#include "common/pose2.h"

namespace wheelslam::backend {

struct G2oGraph {
  std::vector<int> ids;              ///< g2o vertex id of each node, in file order
  std::vector<common::Pose2> poses;  ///< initial guess of each node
  std::vector<bool> fixed;           ///< FIX lines
  /// from/to are node indices (positions in `ids`); is_loop = the ids are not consecutive.
  std::vector<common::RelativePoseConstraint> edges;
  int num_loops() const;
};

G2oGraph ReadG2o(std::istream& in, const std::string& source);
G2oGraph ReadG2oFile(const std::string& path);

/// Writes the vertices with `poses` (same order as graph.ids) and the graph's edges. With the
/// solve's `results` (one per edge), each loop edge the robust solve rejected or down-weighted
/// (weight < 0.5) is followed by a comment line (readers skip it)
///   # LOOP_STATUS from to rejected|downweighted chi2 weight
void WriteG2o(std::ostream& out, const G2oGraph& graph, const std::vector<common::Pose2>& poses,
              const std::vector<ConstraintResult>* results = nullptr);

/// The status G2o comment lines and loops.csv use for a loop's result: used, downweighted or
/// rejected.
const char* LoopStatus(const ConstraintResult& result);

/// Ground-truth node poses: either one `x y theta` line per node (node i on the i-th data line)
/// or `id x y theta` lines. Returns the poses in the order of graph.ids; throws DataError when a
/// node of the graph has no ground truth or a line is malformed.
std::vector<common::Pose2> ReadGroundTruthPoses(const std::string& path, const G2oGraph& graph);

}  // namespace wheelslam::backend
