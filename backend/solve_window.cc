#include "backend/solve_window.h"

#include <algorithm>
#include <utility>

#include "backend/odometry.h"

namespace wheelslam::backend {

SolveWindow::SolveWindow(int first_row, int last_row, int spacing,
                         const std::vector<UncertainPose2>& increments, int held_prefix,
                         std::vector<int> seams)
    : first_row_(first_row),
      last_row_(last_row),
      spacing_(spacing),
      held_prefix_(held_prefix),
      seams_(std::move(seams)),
      increments_(increments) {
  node_rows_.reserve((last_row - first_row) / spacing + 2 + 2 * seams_.size());
  if (seams_.empty()) {
    for (int r = first_row; r <= last_row; r += spacing) node_rows_.push_back(r);
  } else {
    // Per drive: its first row, the keyframes after it, its last row.
    for (size_t k = 0; k <= seams_.size(); ++k) {
      const int begin = k == 0 ? first_row : seams_[k - 1];
      const int end = k == seams_.size() ? last_row : seams_[k] - 1;
      node_rows_.push_back(begin);
      for (int r = (begin / spacing + 1) * spacing; r <= end; r += spacing) node_rows_.push_back(r);
      if (node_rows_.back() != end) node_rows_.push_back(end);
    }
  }
  if (node_rows_.back() != last_row) node_rows_.push_back(last_row);
  const int n = num_nodes();
  last_keyframe_ =
      node_rows_[n - 1] == last_row && last_row % spacing != 0 ? node_rows_[n - 2] : last_row;
  tail_begin_ = std::max(seams_.empty() ? 0 : seams_.back(), last_row - spacing);
  to_tail_.resize(last_row - tail_begin_ + 1);
  for (int r = last_row - 1; r >= tail_begin_; --r) {
    to_tail_[r - tail_begin_] = ComposeUncertain(increments_[r + 1], to_tail_[r + 1 - tail_begin_]);
  }
}

int SolveWindow::NearestNodeRow(int row) const {
  if (row < held_prefix_) return row;
  if (!seams_.empty()) {
    // The nodes about the row within its drive (whose first and last rows are nodes).
    const auto above = std::upper_bound(node_rows_.begin(), node_rows_.end(), row);
    const int below = *(above - 1);
    if (below == row || above == node_rows_.end() || BeginsDriveRow(*above)) return below;
    return *above - row < row - below ? *above : below;
  }
  const int below = row - row % spacing_;
  const int above = below + spacing_;
  if (above > last_keyframe_) {
    return last_row_ - row < row - below ? last_row_ : below;
  }
  return above - row < row - below ? above : below;
}

int SolveWindow::NodeIndex(int node_row) {
  if (node_row == last_row_) return num_nodes() - 1;
  if (!seams_.empty() && node_row >= first_row_) return WindowNodeIndex(node_row);
  if (node_row >= first_row_) return (node_row - first_row_) / spacing_;
  const auto inserted =
      held_index_.emplace(node_row, num_nodes() + static_cast<int>(held_rows_.size()));
  if (inserted.second) held_rows_.push_back(node_row);
  return inserted.first->second;
}

UncertainPose2 SolveWindow::Odometry(int from, int to) const {
  if (to == last_row_ && from >= tail_begin_) return to_tail_[from - tail_begin_];
  if (from == last_row_ && to >= tail_begin_) return InverseUncertain(to_tail_[to - tail_begin_]);
  return RelativeOdometry(increments_, from, to);
}

}  // namespace wheelslam::backend
