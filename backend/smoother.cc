#include "backend/smoother.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "backend/lane_stage.h"
#include "backend/pass_pairs.h"
#include "backend/relative_pose_cost.h"
#include "backend/solve_window.h"
#include "common/angles.h"
#include "common/dead_reckoning.h"

namespace wheelslam::backend {
namespace {

// Calibrations of the re-solves during the run (docs/experiments/backend-incremental.md and
// backend-calibration.md), measured on the simulated scenarios and the 32-lap campus drive:
// - a re-solve's Levenberg-Marquardt iteration cap and relative cost-decrease tolerance (the
//   final solve's are PoseGraphOptions'): a warm-started re-solve is done when its step gains
//   less than this fraction of the cost;
constexpr int kResolveMaxIterations = 10;
constexpr double kResolveFunctionTolerance = 1e-3;
// - a revisit that grew by fewer rows than this since its offset was estimated keeps that
//   estimate and its constraints during the run: the estimate reads the whole revisit's
//   profiles, so re-estimating it at every closure costs its length per closure, and its
//   constraints come every sample_spacing_rows anyway. Finish() estimates every revisit from all
//   its closures.
constexpr int kRevisitRefreshRows = 40;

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

// One FNV-1a step: the revisit cache's keys hash their members.
uint64_t FnvMix(uint64_t hash, uint64_t value) { return (hash ^ value) * 1099511628211ull; }

// The reason of a revisit's status (RevisitReport::reason), the first that applies: why the
// model or the graph set it aside; else, for a revisit in the graph, what limited its pull.
const char* RevisitReason(const RevisitReport& r, bool inconsistent, bool low_roll_correlation) {
  if (inconsistent) return low_roll_correlation ? "roll correlation" : "curvature residual";
  if (r.num_constraints == 0) return "tight turn";
  if (r.num_in_graph == 0) return "not in graph";
  if (r.num_rejected == r.num_in_graph) return "chi2 gate";
  if (r.num_rejected > 0) return "partly rejected";
  if (r.num_downweighted == r.num_in_graph) return "robust loss";
  if (r.num_downweighted > 0) return "partly down-weighted";
  if (r.lane_offset_m != 0.0) return "other lane";
  if (!r.located) return "fallback std";
  return "agrees";
}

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
  configured_noise_ = noise_;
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

void Smoother::SetPriorMap(int first_row, std::vector<common::Pose2> poses,
                           const UncertainPose2& start, std::vector<int> map_starts) {
  if (has_update_) throw std::invalid_argument("Smoother::SetPriorMap after an update");
  if (first_row < 1 || first_row >= num_rows_ || static_cast<int>(poses.size()) != first_row ||
      first_row % options_.keyframe_spacing_rows != 0 ||
      first_row % options_.final_keyframe_spacing_rows != 0) {
    throw std::invalid_argument(
        "Smoother::SetPriorMap: the drive's row 0 (" + std::to_string(first_row) +
        ") must be a multiple of both keyframe spacings below the rows held (" +
        std::to_string(num_rows_) + "), with one map pose per row before it (" +
        std::to_string(poses.size()) + ")");
  }
  if (map_starts.empty() || !std::is_sorted(map_starts.begin(), map_starts.end()) ||
      map_starts.front() < 0 || map_starts.back() >= first_row) {
    throw std::invalid_argument("Smoother::SetPriorMap: the map drives' first rows must be "
                                "ascending, in [0, " + std::to_string(first_row) + ")");
  }
  options_.revisit.prior_map_starts = std::move(map_starts);
  options_.revisit.prior_map_starts.push_back(first_row);
  prior_poses_ = std::move(poses);
  if (!start.covariance.isZero()) start_prior_ = start;
  // The dead reckoning: the map's poses, then the drive's from its start.
  std::copy(prior_poses_.begin(), prior_poses_.end(), dr_.begin());
  SetStart(start.pose);
}

void Smoother::SetStart(const common::Pose2& start) {
  if (has_update_) throw std::invalid_argument("Smoother::SetStart after an update");
  dr_[HeldPrefix()] = start;
  for (int r = HeldPrefix() + 1; r < num_rows_; ++r) {
    dr_[r] = dr_[r - 1];
    common::DeadReckoningStep(rows_[r].distance, rows_[r].heading_increment, &dr_[r]);
  }
}

void Smoother::SetJointMap(JointMap joint) {
  if (has_update_) throw std::invalid_argument("Smoother::SetJointMap after an update");
  const std::vector<int>& starts = options_.revisit.prior_map_starts;  // with the drive's row 0
  if (HeldPrefix() == 0 || joint.starts.size() + 2 != starts.size()) {
    throw std::invalid_argument(
        "Smoother::SetJointMap: needs a prior map (SetPriorMap) and a start per map drive after "
        "the first");
  }
  for (size_t j = 0; j < joint.closures.size(); ++j) {
    const common::LoopClosure& c = joint.closures[j];
    if (c.matched_row < starts.front() || c.matched_row >= c.row || c.row >= HeldPrefix() ||
        (j > 0 && c.row < joint.closures[j - 1].row)) {
      throw std::invalid_argument("Smoother::SetJointMap: map closure (row " +
                                  std::to_string(c.row) + ", matched row " +
                                  std::to_string(c.matched_row) +
                                  ") outside the map's rows or out of order");
    }
  }
  // The map drives' dead reckoning, each from its first map pose: the odometry's shape between
  // their nodes (Interpolate) and the batch check's start.
  for (size_t k = 0; k + 1 < starts.size(); ++k) {
    for (int r = starts[k] + 1; r < starts[k + 1]; ++r) {
      dr_[r] = dr_[r - 1];
      common::DeadReckoningStep(rows_[r].distance, rows_[r].heading_increment, &dr_[r]);
    }
  }
  joint_ = std::move(joint);
}

bool Smoother::SameDrive(int a, int b) const {
  const std::vector<int>& starts = options_.revisit.prior_map_starts;
  return DriveIndex(starts, a) == DriveIndex(starts, b);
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

ConstraintUnit& Smoother::Constraints(const common::LoopClosure& closure) {
  const uint64_t key =
      (static_cast<uint64_t>(closure.row) << 32) | static_cast<uint32_t>(closure.matched_row);
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    ConstraintUnit cached;
    cached.refined = RefineClosure(closure, rows_, options_.constraint);
    cached.constraints = ClosureConstraints(cached.refined, rows_, options_.constraint);
    cached.snapped.resize(cached.constraints.size());
    cached.rejected.assign(cached.constraints.size(), false);
    cached.SetMaxRow();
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

ConstraintUnit& Smoother::RevisitConstraints(
    const std::vector<common::LoopClosure>& closures, RevisitSpan span) {
  const RevisitKey key = KeyOf(closures, span);
  auto it = revisit_cache_.find(key);
  if (it == revisit_cache_.end()) {
    ConstraintUnit cached;
    cached.SetRevisit(EstimateRevisit(closures, span, rows_, options_.revisit));
    it = revisit_cache_.emplace(key, std::move(cached)).first;
  }
  return it->second;
}

std::vector<common::RelativePoseConstraint> Smoother::OdometryFactors(
    const SolveWindow& window, std::vector<OdometryBiasJacobians>* bias) {
  const std::vector<int>& node_rows = window.node_rows();
  const int spacing = window.spacing();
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
    if (window.BeginsDrive(static_cast<int>(j + 1))) continue;  // no odometry between drives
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
  grouping_.Update(closures, keep, options_.revisit, /*one_per_closure=*/!RevisitModel());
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
  const auto use = [&](int u, std::map<RevisitKey, ConstraintUnit>::iterator it) {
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
  constexpr int refresh = kRevisitRefreshRows;
  static_assert(refresh > 0, "a revisit is re-estimated after it grew");
  for (int u : grouping_.changed()) {
    const RevisitSpan& span = spans[u];
    if (!RevisitModel()) {
      units_[u] = &Constraints(closures[span.first()]);
      continue;
    }
    // During the run a revisit keeps an estimate that began at the same closure and ended
    // within kRevisitRefreshRows of its last row: it grew, or the best lineage switched to a
    // sibling that shares the revisit's start (the best lineage flips between siblings), or back.
    const common::LoopClosure& first = closures[span.first()];
    const int last_row = closures[span.last()].row;
    auto found = revisit_cache_.end();
    if (!final) {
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
  if (final && RevisitModel()) {
    // Units kept from an earlier estimate: estimated from all their closures.
    for (int u = 0; u < num_spans; ++u) {
      if (unit_keys_[u] == key_of(spans[u])) continue;
      old_keys.push_back(unit_keys_[u]);
      estimate(u);
    }
  }
  if (!RevisitModel()) return;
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
  if (row < HeldPrefix()) return prior_poses_[row];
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
    solved_drift_ = 0.0;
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
  if (!joint_) {
    Solve(num_rows_ - 1, closures, /*final=*/true);
    return;
  }
  // A joint map: the map drives' closures (all before the drive's rows), then the drive's.
  std::vector<common::LoopClosure> all = joint_->closures;
  all.insert(all.end(), closures.begin(), closures.end());
  unchanged_since_solve_ = 0;
  Solve(num_rows_ - 1, all, /*final=*/true);
}

void Smoother::Solve(int last_row, const std::vector<common::LoopClosure>& closures, bool final) {
  const auto solve_start = std::chrono::steady_clock::now();
  // 1. The closures new since the last solve lie within the rows processed so far (those before
  //    the kept prefix were checked by an earlier solve, whose last row was not larger).
  const size_t keep = std::min(unchanged_since_solve_, grouping_.size());
  CheckClosures(closures, keep, last_row);
  // 2. The loop units: regrouped and re-estimated only where the closure list changed.
  SyncUnits(closures, keep, final);
  unchanged_since_solve_ = closures.size();
  for (ConstraintUnit* unit : units_) unit->lane_offset_m = 0.0;
  // 3. The window: the nodes this solve frees (all of them, or the newest ones of a re-solve).
  const int spacing = final ? options_.final_keyframe_spacing_rows : options_.keyframe_spacing_rows;
  //    A joint map's final solve frees every drive's rows: from the first map drive's row 0, a
  //    seam where each later drive begins.
  const bool joint = JointSolve(final);
  const std::vector<int>& map_starts = options_.revisit.prior_map_starts;
  const int held = joint ? map_starts.front() : HeldPrefix();
  const int first_row = joint ? held : FirstWindowRow(last_row, spacing, final);
  // 4. The final solve searches the pass pairs' unlocated revisits again about their pair's
  //    joint offset. A solve that frees every node measures the odometry's heading noise from
  //    the revisits and shares the fallbacks' along errors per pass pair (the windowed ones
  //    keep both).
  if (final && RevisitModel()) {
    SearchPassPairs(closures, grouping_.spans(), rows_, options_.revisit, units_);
  }
  if (first_row == held && RevisitModel()) {
    CalibrateHeadingNoise(final);
    ShareFallbackAlongErrors(units_, options_.revisit.prior_map_starts);
  }
  SolveWindow window(first_row, last_row, spacing, increments_, held,
                     joint ? std::vector<int>(map_starts.begin() + 1, map_starts.end())
                           : std::vector<int>());
  // 5. The odometry factors, the bias states and the loop factors, built in every stage.
  StageSetup setup = StageSetupOf(window, final);
  const std::vector<double> bias_start = BiasStart(setup.bias);
  GraphStages stages(std::move(setup), &window, bias_start, /*linear_start=*/solved_rows_.empty());
  // 6. Solve with the robust schedule; in the final solve with the lane stage (choose, verify).
  std::vector<common::Pose2> initial;
  initial.reserve(window.node_rows().size());
  for (int r : window.node_rows()) initial.push_back(WarmStart(r));
  const LaneOptions lanes{options_.revisit.lane_width_m, options_.revisit.lane_change_probability,
                          options_.revisit.verify_lanes};
  // (A joint solve of several drives takes every revisit in its own lane: re-choosing them, or
  // keeping the map runs' choices, measured worse against the truth:
  // docs/experiments/prior-map.md.)
  const StageResult result = final && RevisitModel() && lanes.lane_width_m > 0.0 && !joint
                                 ? SolveWithLanes(lanes, initial, &stages)
                                 : stages.Run(false, initial, {});
  // 7. Store the solution: the warm start of the next solve.
  StoreSolution(window, stages.setup().bias, *result.graph);
  // 8. Report the solve.
  solves_.push_back(ReportOf(result, stages, last_row, final, solve_start));
  if (!final) return;
  // 9. The final outputs, and the batch check of the final constraint set.
  ReportFinal(closures, result, stages);
  if (options_.check_final_batch) CheckFinalBatch(result, &stages);
}

void Smoother::CheckClosures(const std::vector<common::LoopClosure>& closures, size_t keep,
                             int last_row) const {
  for (size_t j = keep; j < closures.size(); ++j) {
    const common::LoopClosure& c = closures[j];
    if (c.row > last_row || c.matched_row < 0 || c.matched_row >= c.row) {
      throw std::invalid_argument("Smoother: closure (row " + std::to_string(c.row) +
                                  ", matched row " + std::to_string(c.matched_row) +
                                  ") outside the rows processed so far (0.." +
                                  std::to_string(last_row) + ")");
    }
  }
}

std::vector<HeadingInnovation> Smoother::HeadingInnovations() const {
  std::vector<HeadingInnovation> out;
  if (!RevisitModel()) return out;
  const double drift_std = options_.heading_drift_std_rad_per_m;
  // The configured model's variance (f = 1), whatever the current factor.
  const double per_row = std::max(configured_noise_.heading_increment_std_rad,
                                  configured_noise_.min_heading_increment_std_rad);
  for (const ConstraintUnit* unit : units_) {
    if (unit == nullptr || unit->revisit.inconsistent) continue;
    std::vector<size_t> kept;
    for (size_t j = 0; j < unit->constraints.size(); ++j) {
      if (!unit->rejected[j]) kept.push_back(j);
    }
    if (kept.empty()) continue;
    // The middle kept constraint (rows a < b) and its heading std alone (not the graph's share).
    const size_t j = kept[kept.size() / 2];
    const common::RelativePoseConstraint& c = unit->constraints[j];
    const int a = std::min(c.from, c.to), b = std::max(c.from, c.to);
    // (Against a prior map the heading between the passes is the two drives', not odometry.)
    if (a == b || !SameDrive(a, b)) continue;
    const double z = c.from < c.to ? c.measurement.heading : -c.measurement.heading;
    HeadingInnovation i;
    i.new_row = b;
    i.offset_rows = b - a;
    i.innovation_rad = common::WrapAngle(dr_[b].heading - dr_[a].heading - z);
    const double length = travelled_[b] - travelled_[a];
    i.model_variance = (b - a) * per_row * per_row + std::pow(drift_std * length, 2);
    const double heading_std = unit->revisit.constraints[j].marginal_std(2);
    i.measurement_variance = heading_std * heading_std;
    out.push_back(i);
  }
  return out;
}

void Smoother::CalibrateHeadingNoise(bool final) {
  // With the configured noise kept, only the final solve's estimate is reported.
  if (!options_.heading_noise_from_revisits && !final) return;
  heading_noise_estimate_ = EstimateVarianceFactor(HeadingInnovations());
  const double factor =
      options_.heading_noise_from_revisits ? OdometryScaleOf(heading_noise_estimate_) : 1.0;
  // During the run the model follows the estimate in steps (each rebuilds the odometry and
  // snaps the loops again); the final solve takes the estimate as it is.
  if (factor == heading_noise_factor_ ||
      (!final && std::abs(std::log(factor / heading_noise_factor_)) < kRecalibrationLogStep)) {
    return;
  }
  heading_noise_factor_ = factor;
  const double scale = std::sqrt(factor);
  noise_.heading_increment_std_rad = configured_noise_.heading_increment_std_rad * scale;
  noise_.min_heading_increment_std_rad = configured_noise_.min_heading_increment_std_rad * scale;
  for (int i = 1; i < num_rows_; ++i) increments_[i] = RowIncrement(rows_[i], noise_);
  // What was composed from the old increments: the cached keyframe odometry, and the loop
  // constraints snapped onto nodes (their row-to-node odometry).
  keyframe_odometry_.clear();
  for (auto& entry : revisit_cache_) entry.second.ForgetSnapped();
  for (auto& entry : cache_) entry.second.ForgetSnapped();
}

int Smoother::FirstWindowRow(int last_row, int spacing, bool final) {
  // Windowed re-solve (backend.incremental.window_nodes; the full-solve thresholds are
  // calibrations): the newest window_nodes keyframes and the newest row are free; the keyframe
  // before them (node 0 of this graph, fixed as PoseGraph's gauge) and the older nodes the
  // window's loop constraints reach are held at the last solution.
  // (Keyframes are counted from the drive's row 0: a prior map's rows are never free.)
  const int num_keyframes = (last_row - HeldPrefix()) / spacing + 1;
  int first_keyframe = 0;
  if (!final && options_.incremental_window_nodes > 0 && !solved_rows_.empty() &&
      num_keyframes > options_.incremental_full_solve_nodes &&
      num_keyframes < last_full_keyframes_ * (1.0 + options_.incremental_full_solve_growth)) {
    first_keyframe = std::max(0, num_keyframes - 1 - options_.incremental_window_nodes);
  }
  if (!final && first_keyframe == 0) last_full_keyframes_ = num_keyframes;
  return HeldPrefix() + first_keyframe * spacing;
}

StageSetup Smoother::StageSetupOf(const SolveWindow& window, bool final) {
  StageSetup setup;
  PoseGraphOptions& graph_options = setup.graph_options;
  graph_options = options_.graph;
  graph_options.max_iterations =
      final ? options_.graph.max_iterations : kResolveMaxIterations;
  graph_options.function_tolerance =
      final ? options_.graph.function_tolerance : kResolveFunctionTolerance;
  graph_options.compute_covariance = final && options_.compute_covariance;
  BiasStates& bias = setup.bias;
  bias.drift = options_.heading_drift_std_rad_per_m > 0.0;
  // The distance scale is considered (held at 0, it only counts in covariances), which only the
  // final solve computes (its own and the lane stage's joint ones): the re-solves leave it out.
  bias.scale = options_.distance_scale_std > 0.0 && final;
  bias.drift_index = bias.drift ? 0 : -1;
  bias.scale_index = bias.scale ? (bias.drift ? 1 : 0) : -1;
  bias.drift_std = options_.heading_drift_std_rad_per_m * std::sqrt(heading_noise_factor_);
  bias.scale_std = options_.distance_scale_std;
  bias.hold_drift = window.windowed();
  setup.odometry_factors = OdometryFactors(window, bias.any() ? &bias.jacobians : nullptr);
  if (JointSolve(final) && bias.drift) {
    // Each map drive's own heading-rate bias after the drive's (and the scale) states: drive d
    // of the window (the map drives, then this one) has its c at more_drift[d].
    const int drives = static_cast<int>(options_.revisit.prior_map_starts.size());
    const int base = 1 + (bias.scale ? 1 : 0);
    for (int d = 0; d + 1 < drives; ++d) bias.more_drift.push_back(base + d);
    for (const common::RelativePoseConstraint& c : setup.odometry_factors) {
      const int d = window.DriveOfRow(window.node_rows()[c.from]);
      bias.factor_drift.push_back(d + 1 < drives ? bias.more_drift[d] : bias.drift_index);
    }
  }
  setup.units = units_;
  setup.fuse_loops = options_.fuse_loops;
  setup.lane_width_m = options_.revisit.lane_width_m;
  setup.held_pose = [this](int row) { return WarmStart(row); };
  if (start_prior_ && !window.windowed()) {
    setup.node_priors.push_back({window.WindowNodeIndex(HeldPrefix()), *start_prior_});
  } else if (JointSolve(final)) {
    // A start known exactly holds the drive's first node (a joint solve has node 0 elsewhere).
    const UncertainPose2 held{WarmStart(HeldPrefix()), Eigen::Matrix3d::Zero()};
    setup.node_priors.push_back({window.WindowNodeIndex(HeldPrefix()), held});
  }
  if (JointSolve(final)) {
    const std::vector<int>& starts = options_.revisit.prior_map_starts;
    for (size_t k = 0; k < joint_->starts.size(); ++k) {
      setup.node_priors.push_back({window.WindowNodeIndex(starts[k + 1]), joint_->starts[k]});
    }
  }
  return setup;
}

std::vector<double> Smoother::BiasStart(const BiasStates& bias) const {
  // [drift], [scale]: warm-started from the last solution (the scale is held at 0).
  std::vector<double> start;
  if (bias.drift) start.push_back(solved_drift_);
  if (bias.scale) start.push_back(0.0);
  start.resize(start.size() + bias.more_drift.size(), 0.0);  // a joint solve's map drives
  return start;
}

void Smoother::StoreSolution(const SolveWindow& window, const BiasStates& bias,
                             const PoseGraph& graph) {
  if (bias.drift) solved_drift_ = graph.scalars()[bias.drift_index];  // held in a windowed re-solve
  const std::vector<int>& node_rows = window.node_rows();
  if (window.windowed()) {
    // The held part of the last solution stays; the window's nodes replace its tail.
    const auto held_end =
        std::lower_bound(solved_rows_.begin(), solved_rows_.end(), window.first_row());
    const size_t kept = static_cast<size_t>(held_end - solved_rows_.begin());
    solved_rows_.resize(kept);
    solved_poses_.resize(kept);
    solved_rows_.insert(solved_rows_.end(), node_rows.begin(), node_rows.end());
    for (int j = 0; j < window.num_nodes(); ++j) solved_poses_.push_back(graph.pose(j));
  } else {
    // The window's nodes (a prior map's held nodes and the start prior's after them stay out).
    solved_rows_ = node_rows;
    solved_poses_ = graph.poses();
    solved_poses_.resize(window.num_nodes());
  }
}

SolveReport Smoother::ReportOf(const StageResult& result, const GraphStages& stages, int last_row,
                               bool final,
                               std::chrono::steady_clock::time_point solve_start) const {
  // (Each stage stored its members' rejections in their units.)
  int num_rejected = 0;
  for (const LoopMember& m : result.members) num_rejected += m.unit->rejected[m.pair] ? 1 : 0;
  SolveReport report;
  report.row = last_row;
  report.iterations = result.summary.iterations;
  // The whole re-solve: bookkeeping, graph construction and Ceres (summary.seconds is Ceres's
  // part with the problem's construction).
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();
  report.initial_cost = result.summary.initial_cost;
  report.final_cost = result.summary.final_cost;
  report.num_nodes = result.graph->num_nodes();
  // Node 0 (row 0 or the window's boundary) is fixed, unless a start prior holds it.
  report.num_free_nodes = 0;
  for (int j = 0; j < stages.window().num_nodes(); ++j) {
    report.num_free_nodes += result.graph->IsFixed(j) ? 0 : 1;
  }
  report.num_loops = static_cast<int>(result.members.size());
  report.num_loop_factors = result.num_factors;
  report.num_rejected = num_rejected;
  report.converged = result.summary.converged;
  report.final = final;
  return report;
}

void Smoother::ReportFinal(const std::vector<common::LoopClosure>& closures,
                           const StageResult& result, const GraphStages& stages) {
  const PoseGraph& graph = *result.graph;
  const std::vector<int>& node_rows = stages.window().node_rows();
  const int num_nodes = stages.window().num_nodes();
  final_graph_ = FinalGraph();
  final_graph_.node_rows = node_rows;
  G2oGraph& exported = final_graph_.graph;
  for (int j = 0; j < num_nodes; ++j) exported.ids.push_back(j);
  exported.poses = solved_poses_;
  // PoseGraph's gauge (node 0), or where start priors hold nodes.
  for (int j = 0; j < num_nodes; ++j) exported.fixed.push_back(graph.IsFixed(j));
  // A prior map's held nodes (at their rows) and the start priors' fixed nodes (at the rows of
  // the nodes they hold).
  const std::vector<int>& held_rows = stages.window().held_rows();
  std::vector<int> anchor_rows;
  for (const StageSetup::NodePrior& p : stages.setup().node_priors) {
    if (!p.pose.covariance.isZero()) anchor_rows.push_back(node_rows[p.node]);
  }
  for (int j = num_nodes; j < graph.num_nodes(); ++j) {
    exported.ids.push_back(j);
    exported.poses.push_back(graph.pose(j));
    exported.fixed.push_back(true);
    const int held = j - num_nodes;
    final_graph_.node_rows.push_back(held < static_cast<int>(held_rows.size())
                                         ? held_rows[held]
                                         : anchor_rows[held - held_rows.size()]);
  }
  for (int k = 0; k < graph.num_constraints(); ++k) {
    // Odometry with its solved bias applied, so the exported graph has the same solution.
    common::RelativePoseConstraint edge = graph.constraint(k);
    edge.measurement = graph.EffectiveMeasurement(k);
    exported.edges.push_back(edge);
  }
  final_graph_.results = graph.results();
  final_graph_.heading_drift_rad_per_m = solved_drift_;
  final_graph_.heading_noise_estimate = heading_noise_estimate_;
  final_graph_.heading_noise_factor = heading_noise_factor_;
  ReportLoops(closures, result, stages);
  ReportRevisits(closures, stages);
  ReportClosures(closures);
  RecoverRows(node_rows, solved_poses_,
              stages.setup().graph_options.compute_covariance && result.summary.covariance_ok
                  ? &graph.covariances()
                  : nullptr);
}

void Smoother::ReportLoops(const std::vector<common::LoopClosure>& closures,
                           const StageResult& stage, const GraphStages& stages) {
  const PoseGraph& graph = *stage.graph;
  const std::vector<RevisitSpan>& spans = grouping_.spans();
  loops_.clear();
  revisit_reports_.assign(stages.setup().units.size(), RevisitReport());
  for (const LoopMember& m : stage.members) {
    const ConstraintResult& result = graph.results()[m.factor];
    const common::RelativePoseConstraint& c = m.constraint();
    const SnappedConstraint& snapped = m.snapped();
    const common::Pose2 a = graph.pose(m.from_node), b = graph.pose(m.to_node);
    const double xa[3] = {a.north, a.east, a.heading}, xb[3] = {b.north, b.east, b.heading};
    const Eigen::Vector3d e = RelativePoseCost::Error(xa, xb, snapped.measurement);
    LoopReport loop;
    // The closure at (or last before) the constraint's newer row.
    const RevisitSpan& span = spans[m.unit_index];
    size_t at = 0;
    while (at + 1 < span.members.size() && closures[span.members[at + 1]].row <= c.to) ++at;
    loop.closure = closures[span.members[at]];
    loop.revisit = m.unit_index;
    loop.measurement = c.measurement;
    loop.measurement.east += m.unit->lane_offset_m;
    loop.lane_offset_m = m.unit->lane_offset_m;
    if (RevisitModel()) {
      const RevisitConstraint& rc = m.unit->revisit.constraints[m.pair];
      loop.matched_row = static_cast<int>(std::floor(rc.matched_position));
      loop.refined_correlation = m.unit->revisit.roll_correlation;
      loop.marginal_std = rc.marginal_std;
      loop.share = rc.share;
      loop.along_share = m.unit->along_share > 0 ? m.unit->along_share : rc.share;
    } else {
      loop.matched_row = m.unit->refined.matched_row;
      loop.refined_correlation = m.unit->refined.correlation;
      loop.marginal_std = SymmetricInverse(c.information).diagonal().cwiseSqrt();
      loop.share = 1;
    }
    loop.from_row = c.from;
    loop.to_row = c.to;
    loop.residual = std::sqrt(e.dot(snapped.information * e));
    loop.weight = result.weight;
    loop.rejected = result.rejected;
    loops_.push_back(loop);
    // Its unit's tally: the weights of the constraints kept, the rejected, the down-weighted.
    RevisitReport& tally = revisit_reports_[m.unit_index];
    tally.weight += result.rejected ? 0.0 : result.weight;
    tally.num_in_graph += 1;
    tally.num_rejected += result.rejected ? 1 : 0;
    tally.num_downweighted += !result.rejected && result.weight < 0.5 ? 1 : 0;
    tally.max_residual = std::max(tally.max_residual, loop.residual);
  }
  std::stable_sort(loops_.begin(), loops_.end(), [](const LoopReport& x, const LoopReport& y) {
    return x.to_row < y.to_row;
  });
}

void Smoother::ReportRevisits(const std::vector<common::LoopClosure>& closures,
                              const GraphStages& stages) {
  const std::vector<RevisitSpan>& spans = grouping_.spans();
  for (size_t u = 0; u < revisit_reports_.size(); ++u) {
    const ConstraintUnit& unit = *stages.setup().units[u];
    const RevisitSpan& span = spans[u];
    RevisitReport& r = revisit_reports_[u];
    r.revisit = static_cast<int>(u);
    r.first_row = closures[span.first()].row;
    r.last_row = closures[span.last()].row;
    r.num_closures = span.size();
    r.lane_offset_m = unit.lane_offset_m;
    r.num_constraints = static_cast<int>(unit.constraints.size());
    if (RevisitModel()) {
      const RevisitEstimate& estimate = unit.revisit;
      r.offset_rows = estimate.offset_rows;
      r.particle_offset_rows = estimate.initial_offset_rows;
      r.offset_std_m = estimate.offset_std_m;
      r.row_step_m = estimate.row_step_m;
      r.located = estimate.located;
      r.pair_located = estimate.pair_located;
      r.compared = estimate.compared;
      r.roll_correlation = estimate.roll_correlation;
      r.curvature_rms_rad = estimate.curvature_rms_rad;
    } else {
      r.offset_rows = r.first_row - (unit.refined.matched_row + unit.refined.fraction);
      r.particle_offset_rows = r.first_row - closures[span.first()].matched_row;
      r.offset_std_m = options_.constraint.along_track_std_m;
      r.row_step_m = rows_[r.first_row].distance;
      r.located = options_.constraint.max_lag_rows > 0;
      r.compared = true;
      r.roll_correlation = unit.refined.correlation;
    }
    r.old_first_row = r.first_row - r.offset_rows;
    r.old_last_row = r.last_row - r.offset_rows;
    const bool inconsistent = RevisitModel() && unit.revisit.inconsistent;
    r.weight = inconsistent || r.num_in_graph == 0 ? 0.0 : r.weight / r.num_in_graph;
    const bool all_rejected = r.num_in_graph > 0 && r.num_rejected == r.num_in_graph;
    // The status of its closures in loops.csv (the rule ReportClosures used to apply itself).
    r.status = inconsistent          ? "inconsistent"
               : all_rejected        ? "rejected"
               : r.num_in_graph == 0 ? "unused"
               : r.weight < 0.5      ? "downweighted"
                                     : "used";
    r.reason = RevisitReason(
        r, inconsistent, unit.revisit.roll_correlation < options_.revisit.min_roll_correlation);
  }
}

void Smoother::ReportClosures(const std::vector<common::LoopClosure>& closures) {
  const std::vector<RevisitSpan>& spans = grouping_.spans();
  closure_reports_.clear();
  for (const RevisitReport& r : revisit_reports_) {
    for (int j : spans[r.revisit].members) {
      ClosureReport report;
      report.closure = closures[j];
      report.revisit = r.revisit;
      // (The closure model's match as refined, not recomputed from the offset: the same bits.)
      report.matched_position =
          RevisitModel() ? closures[j].row - r.offset_rows
                         : units_[r.revisit]->refined.matched_row + units_[r.revisit]->refined.fraction;
      report.offset_std_m = r.offset_std_m;
      report.located = r.located;
      report.weight = r.weight;
      report.rejected = r.status == "inconsistent" || r.status == "rejected";
      report.status = r.status;
      closure_reports_.push_back(report);
    }
  }
}

void Smoother::CheckFinalBatch(const StageResult& output, GraphStages* stages) {
  // The final constraint set (the loops the final solve kept, with their lane offsets) solved
  // once more from scratch: from the dead reckoning (then the linear approximation when that is
  // on), the bias states from 0, without rejection rounds (which would make it another set). The
  // output stays the final solve's; the check says whether the final solve found that set's
  // minimum.
  const std::vector<common::Pose2> output_rows = poses_;
  const std::vector<Eigen::Matrix3d> output_covariances = covariances_;
  const std::vector<common::Pose2> output_nodes = output.graph->poses();
  stages->DisableCovariances();
  // The output's cost in that problem (evaluated once: no graduation, no rejection), to set
  // against the cost the solve from scratch reaches: a robust problem can have more than one
  // minimum, and the costs say which of two different answers fits its constraints better.
  final_graph_.batch_check_output_cost =
      stages->Run(false, output_nodes, {}, StageMode::kCovariance).summary.initial_cost;
  const std::vector<int>& node_rows = stages->window().node_rows();
  std::vector<common::Pose2> scratch;
  scratch.reserve(node_rows.size());
  for (int r : node_rows) scratch.push_back(dr_[r]);
  stages->Restart(/*linear_start=*/true);
  const StageResult batch = stages->Run(false, scratch, {}, StageMode::kFixedSet);
  final_graph_.batch_check_cost = batch.summary.final_cost;
  RecoverRows(node_rows, batch.graph->poses(), nullptr);
  final_graph_.batch_check_max_m = 0.0;
  for (int r = 0; r < num_rows_; ++r) {
    const double d =
        std::hypot(poses_[r].north - output_rows[r].north, poses_[r].east - output_rows[r].east);
    if (d > final_graph_.batch_check_max_m) {
      final_graph_.batch_check_max_m = d;
      final_graph_.batch_check_row = r;
    }
  }
  poses_ = output_rows;
  covariances_ = output_covariances;
}

void Smoother::RecoverRows(const std::vector<int>& node_rows,
                           const std::vector<common::Pose2>& nodes,
                           const std::vector<Eigen::Matrix3d>* node_covariances) {
  poses_.assign(num_rows_, common::Pose2());
  std::copy(prior_poses_.begin(), prior_poses_.end(), poses_.begin());
  covariances_.clear();
  if (node_covariances != nullptr) covariances_.assign(num_rows_, Eigen::Matrix3d::Zero());
  poses_[node_rows[0]] = nodes[0];
  if (node_covariances != nullptr) covariances_[node_rows[0]] = (*node_covariances)[0];
  for (size_t j = 0; j + 1 < node_rows.size(); ++j) {
    const int r0 = node_rows[j], r1 = node_rows[j + 1];
    for (int r = r0 + 1; r <= r1; ++r) {
      poses_[r] = r == r1 ? nodes[j + 1] : Interpolate(r0, nodes[j], r1, nodes[j + 1], r);
      if (node_covariances != nullptr) {
        // (A drive's first row, after another drive's last: its own node's.)
        const bool nearer_start =
            travelled_[r] - travelled_[r0] <= travelled_[r1] - travelled_[r] && SameDrive(r0, r1);
        const size_t n = nearer_start ? j : j + 1;
        const UncertainPose2 node{nodes[n], (*node_covariances)[n]};
        covariances_[r] =
            ComposeUncertain(node, RelativeOdometry(increments_, node_rows[n], r)).covariance;
      }
    }
  }
}

}  // namespace wheelslam::backend
