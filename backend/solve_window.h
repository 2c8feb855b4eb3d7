// The nodes of one solve of the smoother's graph: keyframes at multiples of the spacing from the
// window's first row, plus the newest row. A windowed re-solve (first row > 0) frees only those;
// its node 0 (PoseGraph's gauge) and the older nodes its loop constraints reach are held at the
// last solution ("held nodes", graph indices from num_nodes() on in the order first met).
#pragma once

#include <algorithm>
#include <unordered_map>
#include <vector>

#include "backend/se2_covariance.h"

namespace wheelslam::backend {

class SolveWindow {
 public:
  /// Nodes over [first_row, last_row] (first_row a multiple of spacing) along `increments`
  /// ([i]: row i in row i - 1's frame). Rows before `held_prefix` (a prior map's, held at the
  /// map: Smoother::SetPriorMap) are never free, and a loop reaches each of them as a held node
  /// of its own (no odometry joins them to this drive's rows). `seams` (ascending, in
  /// (first_row, last_row]): rows where another drive begins (a joint solve of prior maps'
  /// drives and this one, Smoother::SetJointMap): each drive's first and last row is a node, its
  /// keyframes are the multiples of the spacing between them, and no odometry crosses a seam.
  SolveWindow(int first_row, int last_row, int spacing,
              const std::vector<UncertainPose2>& increments, int held_prefix = 0,
              std::vector<int> seams = {});

  int first_row() const { return first_row_; }
  int last_row() const { return last_row_; }
  int spacing() const { return spacing_; }
  /// A windowed re-solve: nodes before the first row are held at the last solution.
  bool windowed() const { return first_row_ > held_prefix_; }
  const std::vector<int>& node_rows() const { return node_rows_; }
  int num_nodes() const { return static_cast<int>(node_rows_.size()); }

  /// The node row nearest a row (keyframes, or the newest row past the last keyframe) in the
  /// row's drive.
  int NearestNodeRow(int row) const;
  /// Whether node j > 0 begins a drive (seams): no odometry joins it to node j - 1.
  bool BeginsDrive(int node) const { return BeginsDriveRow(node_rows_[node]); }
  /// The drive (0, 1, ...: the segments between the seams) that holds a window row.
  int DriveOfRow(int row) const {
    return static_cast<int>(std::upper_bound(seams_.begin(), seams_.end(), row) - seams_.begin());
  }
  /// The graph index of a node row; a row before the window becomes a held node.
  int NodeIndex(int node_row);
  /// The graph index of one of the window's node rows.
  int WindowNodeIndex(int node_row) const {
    return static_cast<int>(std::lower_bound(node_rows_.begin(), node_rows_.end(), node_row) -
                            node_rows_.begin());
  }
  /// The rows of the held nodes, by graph index - num_nodes().
  const std::vector<int>& held_rows() const { return held_rows_; }
  /// The row of a graph node (a window node or a held one).
  int RowOfNode(int node) const {
    return node < num_nodes() ? node_rows_[node] : held_rows_[node - num_nodes()];
  }
  /// The pose of row `to` in the frame of row `from`, one of them a node, along the odometry.
  UncertainPose2 Odometry(int from, int to) const;

 private:
  bool BeginsDriveRow(int row) const {
    return !seams_.empty() && std::binary_search(seams_.begin(), seams_.end(), row);
  }

  int first_row_, last_row_, spacing_, held_prefix_;
  std::vector<int> seams_;
  const std::vector<UncertainPose2>& increments_;
  std::vector<int> node_rows_;
  int last_keyframe_;
  std::unordered_map<int, int> held_index_;
  std::vector<int> held_rows_;
  // Rows snapped to the newest node (it moves every solve, so those snaps are not cached) need
  // the odometry from each row near it to it: composed once per solve, backwards.
  int tail_begin_;
  std::vector<UncertainPose2> to_tail_;  // [r - tail_begin_]: row r -> the newest row
};

}  // namespace wheelslam::backend
