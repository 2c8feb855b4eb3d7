#include "backend/smoother.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "backend/relative_pose_cost.h"
#include "common/angles.h"
#include "common/dead_reckoning.h"
#include "common/error.h"

namespace wheelslam::backend {
namespace {

// The DR rows' nominal spacing (interfaces.md: a row every 0.5 m of travel).
constexpr double kNominalRowSpacingM = 0.5;

Eigen::Matrix3d SymmetricInverse(const Eigen::Matrix3d& m) {
  const Eigen::Matrix3d inv = m.inverse();
  return 0.5 * (inv + inv.transpose());
}

// Length of the common prefix of a stored key list and a closure list, by (row, matched_row).
// A linear scan of two int pairs per closure: a lineage's list changes at its tail, and the
// caller hands the whole list, so nothing cheaper is exact (a lineage switch may share a
// prefix of any length).
size_t CommonPrefix(const std::vector<std::pair<int, int>>& keys,
                    const std::vector<common::LoopClosure>& closures) {
  const size_t n = std::min(keys.size(), closures.size());
  size_t p = 0;
  while (p < n && keys[p].first == closures[p].row && keys[p].second == closures[p].matched_row) {
    ++p;
  }
  return p;
}

void StoreKeys(const std::vector<common::LoopClosure>& closures, size_t keep,
               std::vector<std::pair<int, int>>* keys) {
  keys->resize(keep);
  for (size_t j = keep; j < closures.size(); ++j) {
    keys->emplace_back(closures[j].row, closures[j].matched_row);
  }
}

int MaxRow(const std::vector<common::RelativePoseConstraint>& constraints) {
  int max_row = -1;
  for (const common::RelativePoseConstraint& c : constraints) {
    max_row = std::max({max_row, c.from, c.to});
  }
  return max_row;
}

// One FNV-1a step: the revisit cache's keys hash their members (and a chain's given offset).
uint64_t FnvMix(uint64_t hash, uint64_t value) { return (hash ^ value) * 1099511628211ull; }

}  // namespace


Smoother::Smoother(const BackendOptions& options, const std::vector<common::DrRow>& rows,
                   int num_rows, double initial_heading_rad, double distance_std_ratio,
                   double heading_increment_std_rad)
    : options_(options), num_rows_(num_rows) {
  options_.Validate();
  if (num_rows < 1 || num_rows > static_cast<int>(rows.size())) {
    throw std::invalid_argument("Smoother: num_rows " + std::to_string(num_rows) + " outside [1, " +
                                std::to_string(rows.size()) + "]");
  }
  if (!(distance_std_ratio >= 0.0) || !(heading_increment_std_rad >= 0.0) ||
      !std::isfinite(distance_std_ratio) || !std::isfinite(heading_increment_std_rad) ||
      !std::isfinite(initial_heading_rad)) {
    throw std::invalid_argument("Smoother: motion noise must be finite and >= 0");
  }
  noise_.distance_std_ratio =
      options_.distance_std_ratio >= 0.0 ? options_.distance_std_ratio : distance_std_ratio;
  noise_.heading_increment_std_rad = options_.heading_increment_std_rad >= 0.0
                                         ? options_.heading_increment_std_rad
                                         : heading_increment_std_rad;
  noise_.min_distance_std_m = options_.min_distance_std_m;
  noise_.min_heading_increment_std_rad = options_.min_heading_increment_std_rad;
  noise_.lateral_std_m = options_.lateral_std_m;
  noise_.heading_scale_std_ratio = options_.heading_scale_std_ratio;
  rows_.assign(rows.begin(), rows.begin() + num_rows);
  dr_ = DeadReckon(rows_, num_rows, initial_heading_rad);
  increments_.resize(num_rows);
  travelled_.assign(num_rows, 0.0);
  for (int i = 1; i < num_rows; ++i) {
    increments_[i] = RowIncrement(rows_[i], noise_);
    travelled_[i] = travelled_[i - 1] + rows_[i].distance;
  }
}

void Smoother::AddRow(const common::DrRow& row) {
  // The same arithmetic as the constructor's, one row at a time (DeadReckoningStep is what
  // IntegrateDeadReckoning applies), so a smoother grown row by row equals one built at once.
  common::Pose2 pose = dr_.back();
  common::DeadReckoningStep(row.distance, row.heading_increment, &pose);
  rows_.push_back(row);
  dr_.push_back(pose);
  increments_.push_back(RowIncrement(row, noise_));
  travelled_.push_back(travelled_.back() + row.distance);
  ++num_rows_;
}

void Smoother::Reserve(int rows) {
  if (rows <= 0) return;
  rows_.reserve(rows);
  dr_.reserve(rows);
  increments_.reserve(rows);
  travelled_.reserve(rows);
}

common::Pose2 Smoother::Estimate(int row) const {
  if (row < 0 || row >= num_rows_) {
    throw std::invalid_argument("Smoother::Estimate: row " + std::to_string(row) +
                                " outside [0, " + std::to_string(num_rows_) + ")");
  }
  return WarmStart(row);
}

Smoother::CachedClosure& Smoother::Constraints(const common::LoopClosure& closure) {
  const uint64_t key =
      (static_cast<uint64_t>(closure.row) << 32) | static_cast<uint32_t>(closure.matched_row);
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    CachedClosure cached;
    cached.refined = RefineClosure(closure, rows_, options_.constraint);
    cached.constraints = ClosureConstraints(cached.refined, rows_, options_.constraint);
    cached.snapped.resize(cached.constraints.size());
    cached.rejected.assign(cached.constraints.size(), false);
    cached.max_row = MaxRow(cached.constraints);
    it = cache_.emplace(key, std::move(cached)).first;
  }
  return it->second;
}

Smoother::RevisitKey Smoother::KeyOf(const std::vector<common::LoopClosure>& closures,
                                     const RevisitSpan& span) {
  uint64_t hash = 1469598103934665603ull;  // FNV-1a over the members' (row, matched_row)
  for (int j : span.members) {
    for (const int v : {closures[j].row, closures[j].matched_row}) {
      hash = FnvMix(hash, static_cast<uint32_t>(v));
    }
  }
  const common::LoopClosure& first = closures[span.first()];
  return RevisitKey(first.row, first.matched_row, closures[span.last()].row, span.size(), hash);
}

Smoother::CachedClosure& Smoother::RevisitConstraints(
    const std::vector<common::LoopClosure>& closures, RevisitSpan span) {
  const RevisitKey key = KeyOf(closures, span);
  auto it = revisit_cache_.find(key);
  if (it == revisit_cache_.end()) {
    CachedClosure cached;
    cached.revisit = EstimateRevisit(closures, span, rows_, options_.revisit);

    if (!cached.revisit.inconsistent) {
      for (const RevisitConstraint& rc : cached.revisit.constraints) {
        cached.constraints.push_back(rc.constraint);
      }
    }
    cached.snapped.resize(cached.constraints.size());
    cached.rejected.assign(cached.constraints.size(), false);
    cached.max_row = MaxRow(cached.constraints);
    it = revisit_cache_.emplace(key, std::move(cached)).first;
  }
  return it->second;
}

std::vector<int> Smoother::NodeRows(int first_row, int last_row, int spacing) {
  std::vector<int> nodes;
  nodes.reserve((last_row - first_row) / spacing + 2);
  for (int r = first_row; r <= last_row; r += spacing) nodes.push_back(r);
  if (nodes.back() != last_row) nodes.push_back(last_row);
  return nodes;
}

std::vector<common::RelativePoseConstraint> Smoother::OdometryFactors(
    const std::vector<int>& node_rows, int spacing, std::vector<OdometryBiasJacobians>* bias) {
  // Odometry between consecutive keyframes of the re-solves' spacing is cached (by keyframe
  // index, filled in order), with its bias Jacobians.
  const bool cacheable = spacing == options_.keyframe_spacing_rows;
  std::vector<common::RelativePoseConstraint> factors;
  factors.reserve(node_rows.size());
  if (bias != nullptr) {
    bias->clear();
    bias->reserve(node_rows.size());
  }
  for (size_t j = 0; j + 1 < node_rows.size(); ++j) {
    const int a = node_rows[j], b = node_rows[j + 1];
    const bool between_keyframes = cacheable && a % spacing == 0 && b == a + spacing;
    UncertainPose2 odo;
    if (between_keyframes) {
      const size_t k = static_cast<size_t>(a / spacing);
      while (keyframe_odometry_.size() <= k) {
        const int r = static_cast<int>(keyframe_odometry_.size()) * spacing;
        keyframe_odometry_.push_back(ChainIncrements(increments_, r, r + spacing));
      }
      odo = keyframe_odometry_[k];
      if (bias != nullptr) {
        while (keyframe_bias_.size() <= k) {
          const int r = static_cast<int>(keyframe_bias_.size()) * spacing;
          keyframe_bias_.push_back(ChainBiasJacobians(rows_, r, r + spacing));
        }
        bias->push_back(keyframe_bias_[k]);
      }
    } else {
      odo = ChainIncrements(increments_, a, b);
      if (bias != nullptr) bias->push_back(ChainBiasJacobians(rows_, a, b));
    }
    common::RelativePoseConstraint c;
    c.from = static_cast<int>(j);
    c.to = static_cast<int>(j + 1);
    c.measurement = odo.pose;
    c.information = SymmetricInverse(odo.covariance);
    factors.push_back(c);
  }
  return factors;
}

void Smoother::SyncUnits(const std::vector<common::LoopClosure>& closures, size_t keep,
                         bool final) {
  ++syncs_;
  grouping_.Update(closures, keep, options_.revisit, /*one_per_closure=*/!options_.revisit_model);
  const std::vector<RevisitSpan>& spans = grouping_.spans();
  const int num_spans = static_cast<int>(spans.size());
  // The keys of the spans that changed or went: their cache entries retire unless a span of
  // the new list uses them again (a key names its first closure, so no unchanged span can).
  std::vector<RevisitKey> old_keys;
  for (int u : grouping_.changed()) {
    if (u < static_cast<int>(unit_keys_.size())) old_keys.push_back(unit_keys_[u]);
  }
  for (int u = num_spans; u < static_cast<int>(unit_keys_.size()); ++u) {
    old_keys.push_back(unit_keys_[u]);
  }
  units_.resize(num_spans, nullptr);
  unit_keys_.resize(num_spans);
  std::vector<RevisitKey> new_keys;
  const auto key_of = [&closures](const RevisitSpan& span) { return KeyOf(closures, span); };
  const auto use = [&](int u, std::map<RevisitKey, CachedClosure>::iterator it) {
    // An entry taken up again after it retired starts as a new one would: without the
    // rejections of the solves long ago that last saw it (measured: carrying them moved the
    // 8-lap campus run's final solution by up to 3.3 m).
    if (!it->second.in_use) std::fill(it->second.rejected.begin(), it->second.rejected.end(), false);
    it->second.in_use = true;
    units_[u] = &it->second;
    unit_keys_[u] = it->first;
    new_keys.push_back(it->first);
  };
  const auto estimate = [&](int u) {
    RevisitConstraints(closures, spans[u]);
    use(u, revisit_cache_.find(key_of(spans[u])));
  };
  const int refresh = options_.incremental_revisit_refresh_rows;
  for (int u : grouping_.changed()) {
    const RevisitSpan& span = spans[u];
    if (!options_.revisit_model) {
      units_[u] = &Constraints(closures[span.first()]);
      continue;
    }
    // During the run a revisit keeps an estimate that began at the same closure and ended
    // within revisit_refresh_rows of its last row: it grew, or the best lineage switched to a
    // sibling that shares the revisit's start (the best lineage flips between siblings), or back.
    const common::LoopClosure& first = closures[span.first()];
    const int last_row = closures[span.last()].row;
    auto found = revisit_cache_.end();
    if (!final && refresh > 0) {
      int best = refresh;
      for (auto it = revisit_cache_.lower_bound(
               RevisitKey(first.row, first.matched_row, last_row - refresh + 1, 0, 0));
           it != revisit_cache_.end() && std::get<0>(it->first) == first.row &&
           std::get<1>(it->first) == first.matched_row &&
           std::get<2>(it->first) < last_row + refresh;
           ++it) {
        const int distance = std::abs(std::get<2>(it->first) - last_row);
        if (distance < best) {
          best = distance;
          found = it;
        }
      }
    }
    if (found != revisit_cache_.end()) {
      use(u, found);
    } else {
      estimate(u);
    }
  }
  if (final && options_.revisit_model) {
    // Units kept from an earlier estimate: estimated from all their closures.
    for (int u = 0; u < num_spans; ++u) {
      if (unit_keys_[u] == key_of(spans[u])) continue;
      old_keys.push_back(unit_keys_[u]);
      estimate(u);
    }
  }
  if (!options_.revisit_model) return;
  // Memory follows the lineage, not the number of solves: an entry no span uses retires, and
  // goes after kRetiredSyncs more syncs unless a span took it up again (siblings that flip).
  std::sort(new_keys.begin(), new_keys.end());
  for (const RevisitKey& key : old_keys) {
    if (std::binary_search(new_keys.begin(), new_keys.end(), key)) continue;
    const auto it = revisit_cache_.find(key);
    if (it == revisit_cache_.end() || !it->second.in_use) continue;
    it->second.in_use = false;
    retired_.emplace_back(key, syncs_);
  }
  constexpr int64_t kRetiredSyncs = 256;
  while (!retired_.empty() && (final || retired_.front().second + kRetiredSyncs < syncs_)) {
    const auto it = revisit_cache_.find(retired_.front().first);
    if (it != revisit_cache_.end() && !it->second.in_use) revisit_cache_.erase(it);
    retired_.pop_front();
  }
}

common::Pose2 Smoother::Interpolate(int r0, const common::Pose2& p0, int r1,
                                    const common::Pose2& p1, int r) const {
  const common::Pose2 forward = common::Compose(p0, common::Between(dr_[r0], dr_[r]));
  const common::Pose2 backward = common::Compose(p1, common::Between(dr_[r1], dr_[r]));
  const double span = travelled_[r1] - travelled_[r0];
  const double alpha = span > 0.0 ? (travelled_[r] - travelled_[r0]) / span
                                  : static_cast<double>(r - r0) / static_cast<double>(r1 - r0);
  return {(1.0 - alpha) * forward.north + alpha * backward.north,
          (1.0 - alpha) * forward.east + alpha * backward.east,
          common::WrapAngle(forward.heading +
                            alpha * common::WrapAngle(backward.heading - forward.heading))};
}

common::Pose2 Smoother::WarmStart(int row) const {
  if (solved_rows_.empty()) return dr_[row];
  // Between two solved nodes: interpolated; beyond the last: along the odometry.
  const auto it = std::upper_bound(solved_rows_.begin(), solved_rows_.end(), row);
  const size_t j = static_cast<size_t>(it - solved_rows_.begin()) - 1;
  const int base = solved_rows_[j];
  if (base == row) return solved_poses_[j];
  if (j + 1 < solved_rows_.size()) {
    return Interpolate(base, solved_poses_[j], solved_rows_[j + 1], solved_poses_[j + 1], row);
  }
  return common::Compose(solved_poses_[j], common::Between(dr_[base], dr_[row]));
}

double Smoother::WarmBias(int row) const {
  if (solved_bias_.empty()) return 0.0;
  const auto it = std::upper_bound(solved_rows_.begin(), solved_rows_.end(), row);
  const size_t j = static_cast<size_t>(std::max<ptrdiff_t>(it - solved_rows_.begin() - 1, 0));
  return solved_bias_[std::min(j, solved_bias_.size() - 1)];
}

bool Smoother::Update(int row, const std::vector<common::LoopClosure>& closures) {
  if (row < 0 || row >= num_rows_) {
    throw std::invalid_argument("Smoother::Update: row " + std::to_string(row) + " outside [0, " +
                                std::to_string(num_rows_) + ")");
  }
  return Update(row, closures, CommonPrefix(last_keys_, closures));
}

bool Smoother::Update(int row, const std::vector<common::LoopClosure>& closures,
                      size_t unchanged_prefix) {
  if (row < 0 || row >= num_rows_) {
    throw std::invalid_argument("Smoother::Update: row " + std::to_string(row) + " outside [0, " +
                                std::to_string(num_rows_) + ")");
  }
  const size_t keep = std::min({unchanged_prefix, last_size_, closures.size()});
  if (has_update_ && keep == last_size_ && keep == closures.size()) return false;
  has_update_ = true;
  StoreKeys(closures, keep, &last_keys_);
  last_size_ = closures.size();
  unchanged_since_solve_ = std::min(unchanged_since_solve_, keep);
  if (!options_.solve_every_update) return false;
  if (closures.empty()) {
    // A lineage without closures: the smoothed trajectory is the dead reckoning.
    solved_rows_.clear();
    solved_poses_.clear();
    solved_bias_.clear();
    solved_drift_ = solved_scale_ = 0.0;
    return false;
  }
  Solve(row, closures, /*final=*/false);
  return true;
}

void Smoother::Finish(const std::vector<common::LoopClosure>& closures) {
  // Finish may get another list than the last Update: compared once, in full.
  unchanged_since_solve_ = std::min(unchanged_since_solve_, CommonPrefix(last_keys_, closures));
  StoreKeys(closures, 0, &last_keys_);
  last_size_ = closures.size();
  Solve(num_rows_ - 1, closures, /*final=*/true);
}

void Smoother::Solve(int last_row, const std::vector<common::LoopClosure>& closures, bool final) {
  const auto solve_start = std::chrono::steady_clock::now();
  // Closures before the kept prefix were checked by an earlier solve (whose last row was not
  // larger).
  const size_t keep = std::min(unchanged_since_solve_, grouping_.size());
  for (size_t j = keep; j < closures.size(); ++j) {
    const common::LoopClosure& c = closures[j];
    if (c.row > last_row || c.matched_row < 0 || c.matched_row >= c.row) {
      throw std::invalid_argument("Smoother: closure (row " + std::to_string(c.row) +
                                  ", matched row " + std::to_string(c.matched_row) +
                                  ") outside the rows processed so far (0.." +
                                  std::to_string(last_row) + ")");
    }
  }
  const int spacing = final ? options_.final_keyframe_spacing_rows : options_.keyframe_spacing_rows;
  // Windowed re-solve (backend.incremental.*): the newest window_nodes keyframes and the newest
  // row are free; the keyframe before them (node 0 of this graph, fixed as PoseGraph's gauge)
  // and the older nodes the window's loop constraints reach are held at the last solution.
  const int num_keyframes = last_row / spacing + 1;
  int first_keyframe = 0;
  if (!final && options_.incremental_window_nodes > 0 && !solved_rows_.empty() &&
      num_keyframes > options_.incremental_full_solve_nodes &&
      num_keyframes < last_full_keyframes_ * (1.0 + options_.incremental_full_solve_growth)) {
    first_keyframe = std::max(0, num_keyframes - 1 - options_.incremental_window_nodes);
  }
  if (!final && first_keyframe == 0) last_full_keyframes_ = num_keyframes;
  const bool windowed = first_keyframe > 0;
  const int first_row = first_keyframe * spacing;
  const std::vector<int> node_rows = NodeRows(first_row, last_row, spacing);
  const int num_nodes = static_cast<int>(node_rows.size());
  PoseGraphOptions graph_options = options_.graph;
  graph_options.max_iterations =
      final ? options_.graph.max_iterations : options_.incremental_max_iterations;
  graph_options.function_tolerance =
      final ? options_.graph.function_tolerance : options_.incremental_function_tolerance;
  graph_options.compute_covariance = final && options_.compute_covariance;
  std::vector<common::Pose2> initial;
  initial.reserve(node_rows.size());
  for (int r : node_rows) initial.push_back(WarmStart(r));
  std::unique_ptr<PoseGraph> graph_holder;
  const bool gauss_markov = options_.heading_bias_std_rad_per_m > 0.0;
  const bool drift = options_.heading_drift_std_rad_per_m > 0.0;
  // A considered scale is held at 0 and only counts in covariances, which only the final solve
  // computes (its own and the lane stage's joint ones): the re-solves leave it out.
  const bool scale =
      options_.distance_scale_std > 0.0 && (final || options_.estimate_distance_scale);
  const bool biased = gauss_markov || drift || scale;
  std::vector<OdometryBiasJacobians> odometry_bias;
  const std::vector<common::RelativePoseConstraint> odometry_factors =
      OdometryFactors(node_rows, spacing, biased ? &odometry_bias : nullptr);

  // Nodes sit at multiples of the spacing plus the newest row: the nearest node of a row.
  const int last_keyframe = node_rows[num_nodes - 1] == last_row && last_row % spacing != 0
                                ? node_rows[num_nodes - 2]
                                : last_row;
  const auto nearest_node_row = [&](int row) {
    const int below = row - row % spacing;
    const int above = below + spacing;
    if (above > last_keyframe) {
      return last_row - row < row - below ? last_row : below;
    }
    return above - row < row - below ? above : below;
  };
  // Held nodes before the window (reached by its loop constraints): graph indices from
  // num_nodes on, in the order first met (the same in every stage).
  std::unordered_map<int, int> held_index;
  std::vector<int> held_rows;
  const auto node_index = [&](int node_row) {
    if (node_row == last_row) return num_nodes - 1;
    if (node_row >= first_row) return (node_row - first_row) / spacing;
    const auto inserted =
        held_index.emplace(node_row, num_nodes + static_cast<int>(held_rows.size()));
    if (inserted.second) held_rows.push_back(node_row);
    return inserted.first->second;
  };
  // Every loop constraint of every closure, moved onto its nearest nodes.
  struct Member {
    const common::LoopClosure* closure;
    CachedClosure* cached;
    int pair;
    int from_node, to_node;
    /// Rejected by the last solve that saw it: it starts outside (taken back when the solution
    /// agrees). With backend.incremental.final_fresh_start not in the final solve, which then
    /// starts with every constraint in, as a batch solve of the final set from DR would.
    bool was_rejected;
    int unit;         // index into spans / units
    int factor = -1;  // index of the graph constraint that carries it
  };
  // Rows snapped to the newest node (it moves every solve, so those snaps are not cached) need
  // the odometry from each row near it to it: composed once per solve, backwards.
  const int tail_begin = std::max(0, last_row - spacing);
  std::vector<UncertainPose2> to_tail(last_row - tail_begin + 1);  // [r - tail_begin]: r -> last
  for (int r = last_row - 1; r >= tail_begin; --r) {
    to_tail[r - tail_begin] = ComposeUncertain(increments_[r + 1], to_tail[r + 1 - tail_begin]);
  }
  // The pose of row `to` in the frame of row `from`, one of them a node.
  const auto odometry = [&](int from, int to) {
    if (to == last_row && from >= tail_begin) return to_tail[from - tail_begin];
    if (from == last_row && to >= tail_begin) return InverseUncertain(to_tail[to - tail_begin]);
    return RelativeOdometry(increments_, from, to);
  };
  std::vector<Member> members;
  // Units of constraints: one per revisit (revisit model) or per closure (closure model),
  // regrouped and re-estimated only where the closure list changed.
  SyncUnits(closures, keep, final);
  unchanged_since_solve_ = closures.size();
  const std::vector<RevisitSpan>& spans = grouping_.spans();
  const std::vector<CachedClosure*>& units = units_;
  // Lane hypotheses (final solve of the revisit model): a revisit may have driven another lane
  // than the pass it matched, its true cross-track offset then +-lane_width_m, which the roll
  // cannot tell. A first stage solves with that much more cross-track variance on every revisit
  // constraint (no revisit can bend the graph sideways), each revisit then takes the lane
  // offset its constraints' cross-track residuals favour against the prior odds (max-mixture,
  // Olson and Agarwal, RSS 2012), and the graph is solved again with the chosen offsets, until
  // no choice changes. During the run every revisit is taken in its own lane.
  const double lane_width = options_.revisit.lane_width_m;
  const bool lanes = final && options_.revisit_model && lane_width > 0.0;
  for (CachedClosure* unit : units) unit->lane_offset_m = 0.0;
  // Returns the graph solved in one stage (wide: the lane stage's inflated cross variance).
  // Bias states (BackendOptions::heading_bias_std_rad_per_m etc.): [drift], [scale], then one
  // Gauss-Markov bias per segment of odometry factors; warm-started from the last solution.
  // In a windowed re-solve the constant bias and the bias of the factor before the window are
  // held at the last solution, and the window's first bias follows that one.
  std::vector<double> scalar_start;
  const int drift_index = drift ? 0 : -1;
  const int scale_index = scale ? (drift ? 1 : 0) : -1;
  const int bias_base = (drift ? 1 : 0) + (scale ? 1 : 0);
  if (drift) scalar_start.push_back(solved_drift_);
  if (scale) scalar_start.push_back(solved_scale_);
  // One Gauss-Markov bias per heading_bias_segment_rows of rows (factors starting in the same
  // segment share it): per factor, the final solve's 10 m spacing gave the graph twice its
  // blocks and 5x its solve time for a process correlated over 300 m.
  std::vector<int> segment_of(std::max(num_nodes - 1, 0), 0);
  int num_segments = 0;
  if (gauss_markov) {
    const int rows_per_segment = options_.heading_bias_segment_rows;
    for (int j = 0; j + 1 < num_nodes; ++j) {
      if (j == 0 || node_rows[j] / rows_per_segment != node_rows[j - 1] / rows_per_segment) {
        scalar_start.push_back(WarmBias(node_rows[j]));
        ++num_segments;
      }
      segment_of[j] = num_segments - 1;
    }
  }
  const size_t num_states = scalar_start.size();
  const auto add_bias_states = [&](PoseGraph& graph) {
    for (double x : scalar_start) graph.AddScalar(x);
    if (drift) graph.AddScalarFactor(-1, drift_index, 1.0, options_.heading_drift_std_rad_per_m);
    if (drift && windowed) graph.SetScalarConsidered(drift_index, true);
    int before_window = -1;
    if (gauss_markov && windowed) {
      before_window = graph.AddScalar(WarmBias(first_row - 1));
      graph.SetScalarConsidered(before_window, true);
    }
    if (scale) {
      graph.AddScalarFactor(-1, scale_index, 1.0, options_.distance_scale_std);
      graph.SetScalarConsidered(scale_index, !options_.estimate_distance_scale);
    }
    const double sigma = options_.heading_bias_std_rad_per_m;
    const double tau = options_.heading_bias_correlation_m;
    // With both, the segment biases b_k = c + g_k are the states, a Gauss-Markov process about
    // the constant c (the same model as c + g_k, each odometry factor coupled to one state
    // instead of two: a quarter of the final solve's time on 8 campus laps).
    const int mean = gauss_markov && drift ? drift_index : -1;
    const auto gauss_markov_step = [&](int from, int to, double step) {
      const double phi = std::exp(-step / tau);
      graph.AddScalarFactor(from, to, phi, sigma * std::sqrt(std::max(1.0 - phi * phi, 1e-12)),
                            mean);
    };
    // Distance travelled in the current and the previous segment (the step between their
    // middles).
    double length = 0.0, previous_length = 0.0;
    for (int j = 0; j + 1 < num_nodes; ++j) {
      const OdometryBiasJacobians& jb = odometry_bias[j];
      if (gauss_markov) {
        const int g = bias_base + segment_of[j];
        graph.CoupleScalar(j, g, jb.heading_rate);
        if (j == 0 || segment_of[j] != segment_of[j - 1]) {
          if (j > 0) {
            gauss_markov_step(g - 1, g, 0.5 * (previous_length + length));
            previous_length = length;
            length = 0.0;
          }
          if (j == 0 && before_window >= 0) {
            // From the bias before the window, about a segment's distance back.
            gauss_markov_step(before_window, g,
                              0.5 * options_.heading_bias_segment_rows * kNominalRowSpacingM);
          } else if (j == 0) {
            graph.AddScalarFactor(-1, g, 1.0, sigma, mean);  // the stationary distribution
          }
        }
        length += jb.length;
      }
      if (drift && !gauss_markov) graph.CoupleScalar(j, drift_index, jb.heading_rate);
      if (scale) graph.CoupleScalar(j, scale_index, jb.scale);
    }
  };
  // backend.incremental.final_fresh_start: the final solve's first stage starts with every
  // constraint in, as a batch solve of the final set from DR would.
  bool fresh = final && options_.final_fresh_start;
  // With no earlier solution the first stage starts from the linear approximation.
  bool linear_start = options_.linear_initialization && solved_rows_.empty();
  // kFixedSet: the loops rejected so far are left out and no rejection round runs (the set
  // is the last stage's); kCovariance: the same with one iteration, for the joint covariances
  // at `start`.
  enum class Mode { kSolve, kFixedSet, kCovariance };
  const auto stage = [&](bool wide, const std::vector<common::Pose2>& start,
                         std::vector<std::pair<int, int>> covariance_pairs,
                         Mode mode = Mode::kSolve) {
    const bool covariance_only = mode == Mode::kCovariance;
    PoseGraphOptions stage_options = graph_options;
    stage_options.compute_covariance = graph_options.compute_covariance && !wide;
    // The lane stage only has to say which lane a revisit is nearer: it need not converge as
    // far as the output.
    if (wide) {
      stage_options.function_tolerance =
          std::max(graph_options.function_tolerance, graph_options.intermediate_function_tolerance);
    }
    if (mode != Mode::kSolve) stage_options.reject_outliers = false;
    if (covariance_only) {
      stage_options.max_iterations = 1;
      stage_options.graduated = false;
    }
    graph_holder = std::make_unique<PoseGraph>(stage_options);
    PoseGraph& graph = *graph_holder;
    for (int j = 0; j < num_nodes; ++j) graph.AddNode(start[j]);
    for (const common::RelativePoseConstraint& c : odometry_factors) graph.AddConstraint(c);
    if (biased) add_bias_states(graph);
    members.clear();
    for (size_t u = 0; u < units.size(); ++u) {
      CachedClosure& cached = *units[u];
      // Nearest nodes are at most a spacing after a row: a unit ending that far before the
      // window's first free node touches none.
      if (windowed && cached.max_row + spacing <= first_row) continue;
      for (size_t p = 0; p < cached.constraints.size(); ++p) {
        const common::RelativePoseConstraint& c = cached.constraints[p];
        const int na_row = nearest_node_row(c.from), nb_row = nearest_node_row(c.to);
        if (na_row == nb_row) continue;
        if (windowed && na_row <= first_row && nb_row <= first_row) continue;  // both held
        if (mode != Mode::kSolve && cached.rejected[p]) continue;
        Snapped& snapped = cached.snapped[p];
        if (snapped.from_node_row != na_row || snapped.to_node_row != nb_row ||
            snapped.lane_offset_m != cached.lane_offset_m || snapped.wide != wide) {
          // T_na_nb = T_na_a * T_a_b * T_b_nb, each with its covariance.
          UncertainPose2 z;
          z.pose = c.measurement;
          z.pose.east += cached.lane_offset_m;
          z.covariance = SymmetricInverse(c.information);
          if (wide) {
            const int share = cached.revisit.constraints[p].share;
            z.covariance(1, 1) += share * lane_width * lane_width;
          }
          snapped.lane_offset_m = cached.lane_offset_m;
          snapped.wide = wide;
          const UncertainPose2 moved =
              ComposeUncertain(ComposeUncertain(odometry(na_row, c.from), z), odometry(c.to, nb_row));
          snapped.from_node_row = na_row;
          snapped.to_node_row = nb_row;
          snapped.measurement = moved.pose;
          snapped.information = SymmetricInverse(moved.covariance);
        }
        members.push_back({&closures[spans[u].first()], &cached, static_cast<int>(p),
                           node_index(na_row), node_index(nb_row), cached.rejected[p] && !fresh,
                           static_cast<int>(u)});
      }
    }

    // Graph factors. Members between the same two nodes differ only in their measurement, so one
    // factor with the summed information and the information-weighted mean measurement has the
    // same least-squares cost up to a constant; it carries their count as multiplicity so that
    // the robust treatment acts per member (pose_graph.h). A member that disagrees with its
    // group's mean beyond the gate, or that an earlier solve rejected, stays a factor of its own.
    const auto snapped_of = [](const Member& m) -> const Snapped& {
      return m.cached->snapped[m.pair];
    };
    // The fused measurement and information of members (deviations from the first member's
    // measurement, heading wrapped, information-weighted).
    const auto fuse = [&](const std::vector<int>& group) {
      const common::Pose2& z0 = snapped_of(members[group[0]]).measurement;
      Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
      Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
      for (int j : group) {
        const Snapped& m = snapped_of(members[j]);
        const Eigen::Vector3d d(m.measurement.north - z0.north, m.measurement.east - z0.east,
                                common::WrapAngle(m.measurement.heading - z0.heading));
        information += m.information;
        weighted += m.information * d;
      }
      const Eigen::Vector3d mean = information.ldlt().solve(weighted);
      return std::make_pair(common::Pose2{z0.north + mean.x(), z0.east + mean.y(),
                                          common::WrapAngle(z0.heading + mean.z())},
                            Eigen::Matrix3d(0.5 * (information + information.transpose())));
    };
    const auto add_fused = [&](const std::vector<int>& group,
                               const std::pair<common::Pose2, Eigen::Matrix3d>& fused,
                               bool rejected) {
      common::RelativePoseConstraint g;
      g.from = members[group[0]].from_node;
      g.to = members[group[0]].to_node;
      g.is_loop = true;
      std::tie(g.measurement, g.information) = fused;
      const int factor = graph.AddConstraint(g, rejected, static_cast<int>(group.size()));
      for (int j : group) members[j].factor = factor;
    };
    const auto add_factor = [&](const std::vector<int>& group, bool rejected) {
      add_fused(group, fuse(group), rejected);
    };
    // r^T r of member j against a measurement, with the member's information.
    const auto deviation = [&](int j, const common::Pose2& z) {
      const Snapped& m = snapped_of(members[j]);
      const Eigen::Vector3d d(m.measurement.north - z.north, m.measurement.east - z.east,
                              common::WrapAngle(m.measurement.heading - z.heading));
      return d.dot(m.information * d);
    };
    // The held nodes the members reach, at the last solution.
    for (int j = graph.num_nodes() - num_nodes; j < static_cast<int>(held_rows.size()); ++j) {
      graph.SetFixed(graph.AddNode(WarmStart(held_rows[j])), true);
    }
    // Members ordered by node pair, then by their own order (deterministic).
    std::vector<std::pair<uint64_t, int>> order(members.size());
    for (size_t j = 0; j < members.size(); ++j) {
      order[j] = {(static_cast<uint64_t>(members[j].from_node) << 32) |
                      static_cast<uint32_t>(members[j].to_node),
                  static_cast<int>(j)};
    }
    std::sort(order.begin(), order.end());
    const int num_factors_before = graph.num_constraints();
    std::vector<int> group, agreeing;
    for (size_t begin = 0; begin < order.size();) {
      size_t end = begin;
      while (end < order.size() && order[end].first == order[begin].first) ++end;
      group.clear();
      for (size_t k = begin; k < end; ++k) {
        const int j = order[k].second;
        if (members[j].was_rejected || !options_.fuse_loops) {
          add_factor({j}, members[j].was_rejected);
        } else {
          group.push_back(j);
        }
      }
      if (group.size() > 1) {
        // One pass of the consistency check against the group's fused mean.
        const auto fused = fuse(group);
        agreeing.clear();
        for (int j : group) {
          if (deviation(j, fused.first) > options_.graph.rejection_chi2) {
            add_factor({j}, false);
          } else {
            agreeing.push_back(j);
          }
        }
        if (agreeing.size() == group.size()) {
          add_fused(group, fused, false);
        } else if (!agreeing.empty()) {
          add_factor(agreeing, false);
        }
      } else if (group.size() == 1) {
        add_factor(group, false);
      }
      begin = end;
    }
    const int num_factors = graph.num_constraints() - num_factors_before;
    graph.RequestJointCovariances(std::move(covariance_pairs));
    if (linear_start) graph.InitializeLinear();
    linear_start = false;
    const PoseGraphSummary solved = graph.Solve();
    // The next stage starts from this one's rejections (taken back there when they agree):
    // without them each lane stage re-ran the rejection rounds from the re-solves' set, which
    // was most of the final solve's iterations.
    for (const Member& m : members) m.cached->rejected[m.pair] = graph.results()[m.factor].rejected;
    fresh = false;
    // The next stage starts from this one's biases (not the held one before the window).
    scalar_start.assign(graph.scalars().begin(), graph.scalars().begin() + num_states);
    return std::make_pair(solved, num_factors);
  };

  PoseGraphSummary summary;
  int num_factors = 0;
  std::tie(summary, num_factors) = stage(lanes, initial, {});
  if (lanes) {
    // -2 log of the prior odds: (1 - p) for the same lane, p / 2 for either neighbour.
    const double p = options_.revisit.lane_change_probability;
    const double penalty = 2.0 * std::log(2.0 * (1.0 - p) / p);
    const std::vector<common::Pose2> wide = graph_holder->poses();
    // Cross-track residual of a constraint at the node poses `at` (its rows placed along the
    // odometry from their nodes), and its gradient with respect to the two nodes' poses.
    const auto cross_residual = [&](const std::vector<common::Pose2>& at, const Member& m,
                                    Eigen::Matrix<double, 6, 1>* gradient) {
      const common::RelativePoseConstraint& c = m.cached->constraints[m.pair];
      const common::Pose2& na = at[m.from_node];
      const common::Pose2& nb = at[m.to_node];
      const common::Pose2 from = common::Compose(na, odometry(node_rows[m.from_node], c.from).pose);
      const common::Pose2 to = common::Compose(nb, odometry(node_rows[m.to_node], c.to).pose);
      if (gradient != nullptr) {
        // d/d(node a, node b) of the east component of Between(a, b), a stand-in for the rows'.
        const double sa = std::sin(na.heading), ca = std::cos(na.heading);
        const double dn = nb.north - na.north, de = nb.east - na.east;
        *gradient << sa, -ca, -(ca * dn + sa * de), -sa, ca, 0.0;
      }
      return common::Between(from, to).east - c.measurement.east;
    };
    // The last stage's members of each unit, and the mean cross residual of some of them.
    const auto members_of_units = [&]() {
      std::vector<std::vector<int>> of_unit(units.size());
      for (size_t j = 0; j < members.size(); ++j) of_unit[members[j].unit].push_back(j);
      return of_unit;
    };
    const auto mean_cross_residual = [&](const std::vector<common::Pose2>& at,
                                         const std::vector<int>& own) {
      double sum = 0.0;
      for (int j : own) sum += cross_residual(at, members[j], nullptr);
      return sum / own.size();
    };
    // The max-mixture's cost of a lane offset for a mean cross residual e of that variance.
    const auto lane_cost = [&](double e, double offset, double variance) {
      return (e - offset) * (e - offset) / variance + (offset != 0.0 ? penalty : 0.0);
    };
    // Candidates: revisits whose mean cross residual is nearer a neighbouring lane than their
    // own. For each, the solution's uncertainty of that offset (joint covariance of one
    // member's nodes) decides how much the residual says: a graph that barely knows where the
    // two passes lie relative to each other cannot tell a lane from drift.
    std::vector<int> candidate_units;
    std::vector<double> mean_residual;
    std::vector<std::pair<int, int>> pairs;
    // Copies: the covariance stage below builds its own member list.
    std::vector<Member> representative;
    const std::vector<std::vector<int>> of_unit = members_of_units();
    for (size_t u = 0; u < units.size(); ++u) {
      const std::vector<int>& own = of_unit[u];
      if (own.empty()) continue;
      const double e = mean_cross_residual(wide, own);
      if (std::abs(e) < 0.5 * lane_width) continue;
      const int middle = own[own.size() / 2];
      candidate_units.push_back(static_cast<int>(u));
      mean_residual.push_back(e);
      representative.push_back(members[middle]);
      pairs.emplace_back(members[middle].from_node, members[middle].to_node);
    }
    if (!candidate_units.empty()) {
      // The joint covariances of the candidates' node pairs at the wide solution (a graph
      // without the rejected loops).
      std::tie(summary, num_factors) = stage(true, wide, pairs, Mode::kCovariance);
      const std::vector<Eigen::Matrix<double, 6, 6>>& joint = graph_holder->joint_covariances();
      for (size_t q = 0; q < candidate_units.size(); ++q) {
        const Member& m = representative[q];
        Eigen::Matrix<double, 6, 1> g;
        cross_residual(wide, m, &g);
        const double predicted = joint.size() == pairs.size() ? g.dot(joint[q] * g) : 0.0;
        const double sigma = m.cached->revisit.constraints[m.pair].marginal_std.y();
        const double variance = sigma * sigma + std::max(predicted, 0.0);
        const double e = mean_residual[q];
        double best_cost = lane_cost(e, 0.0, variance), best_offset = 0.0;
        for (const double offset : {-lane_width, lane_width}) {
          const double cost = lane_cost(e, offset, variance);
          if (cost < best_cost) {
            best_cost = cost;
            best_offset = offset;
          }
        }
        units[candidate_units[q]]->lane_offset_m = best_offset;
      }
    }
    std::tie(summary, num_factors) = stage(false, wide, {});
    if (options_.revisit.verify_lanes) {
      // The max-mixture's choice again at the solution: a revisit taken a lane aside whose
      // constraints the graph, solved with that lane, still leaves nearer its own lane goes
      // back to it (its own std, the same prior odds), and the graph is solved again.
      for (int round = 0; round < 3; ++round) {
        const std::vector<common::Pose2> solved = graph_holder->poses();
        const std::vector<std::vector<int>> of_solved = members_of_units();
        bool changed = false;
        for (size_t u = 0; u < units.size(); ++u) {
          const double offset = units[u]->lane_offset_m;
          const std::vector<int>& own = of_solved[u];
          if (offset == 0.0 || own.empty()) continue;
          const double e = mean_cross_residual(solved, own);
          const Member& m = members[own[own.size() / 2]];
          const double sigma = m.cached->revisit.constraints[m.pair].marginal_std.y();
          const double variance = sigma * sigma;
          if (lane_cost(e, 0.0, variance) < lane_cost(e, offset, variance)) {
            units[u]->lane_offset_m = 0.0;
            changed = true;
          }
        }
        if (!changed) break;
        std::tie(summary, num_factors) = stage(false, solved, {});
      }
    }
  }
  PoseGraph& graph = *graph_holder;
  // (stage() stored each member's rejection in its cache entry.)
  int num_rejected = 0;
  for (const Member& m : members) num_rejected += m.cached->rejected[m.pair] ? 1 : 0;
  // The Gauss-Markov biases of this graph's odometry factors (node_rows[j] -> [j + 1]).
  std::vector<double> window_bias;
  if (gauss_markov) {
    for (int j = 0; j + 1 < num_nodes; ++j) {
      window_bias.push_back(graph.scalars()[bias_base + segment_of[j]]);
    }
  }
  if (drift) solved_drift_ = graph.scalars()[drift_index];  // held in a windowed re-solve
  if (scale) solved_scale_ = graph.scalars()[scale_index];
  if (windowed) {
    // The held part of the last solution stays; the window's nodes replace its tail.
    const auto held_end = std::lower_bound(solved_rows_.begin(), solved_rows_.end(), first_row);
    const size_t kept = static_cast<size_t>(held_end - solved_rows_.begin());
    solved_rows_.resize(kept);
    solved_poses_.resize(kept);
    solved_rows_.insert(solved_rows_.end(), node_rows.begin(), node_rows.end());
    for (int j = 0; j < num_nodes; ++j) solved_poses_.push_back(graph.pose(j));
    if (gauss_markov) {
      // Segment k of solved_rows_ runs from solved_rows_[k] to [k + 1]: the held ones up to
      // first_row, then the window's.
      const double last = solved_bias_.empty() ? 0.0 : solved_bias_.back();
      solved_bias_.resize(kept, last);
      solved_bias_.insert(solved_bias_.end(), window_bias.begin(), window_bias.end());
    }
  } else {
    solved_rows_ = node_rows;
    solved_poses_ = graph.poses();
    solved_bias_ = window_bias;
  }

  SolveReport report;
  report.row = last_row;
  report.iterations = summary.iterations;
  // The whole re-solve: bookkeeping, graph construction and Ceres (summary.seconds is Ceres's
  // part with the problem's construction).
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
  report.initial_cost = summary.initial_cost;
  report.final_cost = summary.final_cost;
  report.num_nodes = graph.num_nodes();
  report.num_free_nodes = num_nodes - 1;  // node 0 (row 0 or the window's boundary) is fixed
  report.num_loops = static_cast<int>(members.size());
  report.num_loop_factors = num_factors;
  report.num_rejected = num_rejected;
  report.converged = summary.converged;
  report.final = final;
  solves_.push_back(report);

  if (!final) return;
  final_graph_ = FinalGraph();
  final_graph_.node_rows = node_rows;
  G2oGraph& exported = final_graph_.graph;
  for (int j = 0; j < num_nodes; ++j) exported.ids.push_back(j);
  exported.poses = solved_poses_;
  exported.fixed.assign(num_nodes, false);
  exported.fixed[0] = true;  // PoseGraph's gauge
  for (int k = 0; k < graph.num_constraints(); ++k) {
    // Odometry with its solved bias applied, so the exported graph has the same solution.
    common::RelativePoseConstraint edge = graph.constraint(k);
    edge.measurement = graph.EffectiveMeasurement(k);
    exported.edges.push_back(edge);
  }
  final_graph_.results = graph.results();
  final_graph_.heading_drift_rad_per_m = solved_drift_;
  final_graph_.distance_scale_error = solved_scale_;
  final_graph_.heading_bias_rad_per_m = solved_bias_;
  loops_.clear();
  std::vector<double> unit_weight(units.size(), 0.0);
  std::vector<int> unit_members(units.size(), 0), unit_rejected(units.size(), 0);
  for (const Member& m : members) {
    const ConstraintResult& result = graph.results()[m.factor];
    const common::RelativePoseConstraint& c = m.cached->constraints[m.pair];
    const Snapped& snapped = m.cached->snapped[m.pair];
    const common::Pose2 a = solved_poses_[m.from_node], b = solved_poses_[m.to_node];
    const double xa[3] = {a.north, a.east, a.heading}, xb[3] = {b.north, b.east, b.heading};
    const Eigen::Vector3d e = RelativePoseCost::Error(xa, xb, snapped.measurement);
    LoopReport loop;
    // The closure at (or last before) the constraint's newer row.
    const RevisitSpan& span = spans[m.unit];
    size_t at = 0;
    while (at + 1 < span.members.size() && closures[span.members[at + 1]].row <= c.to) ++at;
    loop.closure = closures[span.members[at]];
    loop.revisit = m.unit;
    loop.measurement = c.measurement;
    loop.measurement.east += m.cached->lane_offset_m;
    loop.lane_offset_m = m.cached->lane_offset_m;
    if (options_.revisit_model) {
      loop.matched_row = static_cast<int>(std::floor(m.cached->revisit.constraints[m.pair].matched_position));
      loop.refined_correlation = m.cached->revisit.roll_correlation;
      loop.marginal_std = m.cached->revisit.constraints[m.pair].marginal_std;
      loop.share = m.cached->revisit.constraints[m.pair].share;
    } else {
      loop.matched_row = m.cached->refined.matched_row;
      loop.refined_correlation = m.cached->refined.correlation;
      loop.marginal_std = SymmetricInverse(c.information).diagonal().cwiseSqrt();
      loop.share = 1;
    }
    loop.from_row = c.from;
    loop.to_row = c.to;
    loop.residual = std::sqrt(e.dot(snapped.information * e));
    loop.weight = result.weight;
    loop.rejected = result.rejected;
    loops_.push_back(loop);
    unit_weight[m.unit] += result.rejected ? 0.0 : result.weight;
    unit_members[m.unit] += 1;
    unit_rejected[m.unit] += result.rejected ? 1 : 0;
  }
  std::stable_sort(loops_.begin(), loops_.end(), [](const LoopReport& x, const LoopReport& y) {
    return x.to_row < y.to_row;
  });
  closure_reports_.clear();
  for (size_t u = 0; u < units.size(); ++u) {
    const CachedClosure& cached = *units[u];
    const bool inconsistent = options_.revisit_model && cached.revisit.inconsistent;
    const double weight = unit_members[u] > 0 ? unit_weight[u] / unit_members[u] : 0.0;
    for (int j : spans[u].members) {
      ClosureReport report;
      report.closure = closures[j];
      report.revisit = static_cast<int>(u);
      if (options_.revisit_model) {
        report.matched_position = closures[j].row - cached.revisit.offset_rows;
        report.offset_std_m = cached.revisit.offset_std_m;
        report.located = cached.revisit.located;
      } else {
        report.matched_position = cached.refined.matched_row + cached.refined.fraction;
        report.offset_std_m = options_.constraint.along_track_std_m;
        report.located = options_.constraint.max_lag_rows > 0;
      }
      report.weight = inconsistent ? 0.0 : weight;
      report.rejected = inconsistent || (unit_members[u] > 0 && unit_rejected[u] == unit_members[u]);
      report.status = inconsistent             ? "inconsistent"
                      : report.rejected        ? "rejected"
                      : unit_members[u] == 0   ? "unused"
                      : weight < 0.5           ? "downweighted"
                                               : "used";
      closure_reports_.push_back(report);
    }
  }
  RecoverRows(
      node_rows, solved_poses_,
      graph_options.compute_covariance && summary.covariance_ok ? &graph.covariances() : nullptr);

  if (options_.check_final_batch) {
    // The final constraint set (the loops the final solve kept, with their lane offsets)
    // solved once more from scratch: from the dead reckoning (then the linear approximation
    // when that is on), the bias states from 0, without rejection rounds (which would make
    // it another set). The output stays the final solve's; the check says whether the final
    // solve found that set's minimum.
    const std::vector<common::Pose2> output_rows = poses_;
    const std::vector<Eigen::Matrix3d> output_covariances = covariances_;
    const std::vector<common::Pose2> output_nodes = graph.poses();
    graph_options.compute_covariance = false;
    // The output's cost in that problem (evaluated once: no graduation, no rejection), to set
    // against the cost the solve from scratch reaches: a robust problem can have more than one
    // minimum, and the costs say which of two different answers fits its constraints better.
    // stage() replaces graph_holder: `graph` is not used after this.
    final_graph_.batch_check_output_cost =
        stage(false, output_nodes, {}, Mode::kCovariance).first.initial_cost;
    std::vector<common::Pose2> scratch;
    scratch.reserve(node_rows.size());
    for (int r : node_rows) scratch.push_back(dr_[r]);
    std::fill(scalar_start.begin(), scalar_start.end(), 0.0);
    linear_start = options_.linear_initialization;
    final_graph_.batch_check_cost = stage(false, scratch, {}, Mode::kFixedSet).first.final_cost;
    RecoverRows(node_rows, graph_holder->poses(), nullptr);
    final_graph_.batch_check_max_m = 0.0;
    for (int r = 0; r < num_rows_; ++r) {
      const double d = std::hypot(poses_[r].north - output_rows[r].north,
                                  poses_[r].east - output_rows[r].east);
      if (d > final_graph_.batch_check_max_m) {
        final_graph_.batch_check_max_m = d;
        final_graph_.batch_check_row = r;
      }
    }
    poses_ = output_rows;
    covariances_ = output_covariances;
  }
}

void Smoother::RecoverRows(const std::vector<int>& node_rows,
                           const std::vector<common::Pose2>& nodes,
                           const std::vector<Eigen::Matrix3d>* node_covariances) {
  poses_.assign(num_rows_, common::Pose2());
  covariances_.clear();
  if (node_covariances != nullptr) covariances_.assign(num_rows_, Eigen::Matrix3d::Zero());
  poses_[node_rows[0]] = nodes[0];
  if (node_covariances != nullptr) covariances_[node_rows[0]] = (*node_covariances)[0];
  for (size_t j = 0; j + 1 < node_rows.size(); ++j) {
    const int r0 = node_rows[j], r1 = node_rows[j + 1];
    for (int r = r0 + 1; r <= r1; ++r) {
      poses_[r] = r == r1 ? nodes[j + 1] : Interpolate(r0, nodes[j], r1, nodes[j + 1], r);
      if (node_covariances != nullptr) {
        const bool nearer_start = travelled_[r] - travelled_[r0] <= travelled_[r1] - travelled_[r];
        const size_t n = nearer_start ? j : j + 1;
        const UncertainPose2 node{nodes[n], (*node_covariances)[n]};
        covariances_[r] =
            ComposeUncertain(node, RelativeOdometry(increments_, node_rows[n], r)).covariance;
      }
    }
  }
}

}  // namespace wheelslam::backend
