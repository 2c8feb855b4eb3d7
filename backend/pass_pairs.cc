#include "backend/pass_pairs.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "backend/se2_covariance.h"

namespace wheelslam::backend {
namespace {

// The unit's constraints with the along error of its offset counted `along_share` times.
void SetAlongShare(ConstraintUnit* unit, int along_share) {
  const int own = static_cast<int>(unit->constraints.size());
  const int along_now = unit->along_share > 0 ? unit->along_share : own;
  unit->along_share = along_share;
  if (along_share == along_now || unit->revisit.constraints.size() != unit->constraints.size()) {
    return;
  }
  for (size_t j = 0; j < unit->constraints.size(); ++j) {
    Eigen::Matrix3d covariance = SymmetricInverse(unit->constraints[j].information);
    covariance += (along_share - along_now) * unit->revisit.constraints[j].along_covariance;
    unit->constraints[j].information = SymmetricInverse(covariance);
  }
  unit->ForgetSnapped();
}

}  // namespace

bool ContinuesPassPair(int row, double offset_rows, int pair_last_row, double pair_offset_rows) {
  return row - pair_last_row <= kPassPairGapRows &&
         std::abs(offset_rows - pair_offset_rows) <= std::max(12.0, 0.02 * pair_offset_rows);
}

int ShareFallbackAlongErrors(const std::vector<ConstraintUnit*>& units) {
  struct Pair {
    int last_row;
    double offset;
    int unlocated = 0;
    std::vector<ConstraintUnit*> members;
  };
  std::vector<Pair> pairs;
  for (ConstraintUnit* unit : units) {
    if (unit == nullptr || unit->constraints.empty()) continue;
    const RevisitEstimate& r = unit->revisit;
    const auto joins = [&r](const Pair& p) {
      return ContinuesPassPair(r.first_row, r.offset_rows, p.last_row, p.offset);
    };
    auto it = std::find_if(pairs.rbegin(), pairs.rend(), joins);
    if (it == pairs.rend()) {
      pairs.push_back({r.last_row, r.offset_rows, 0, {}});
      it = pairs.rbegin();
    }
    it->last_row = std::max(it->last_row, r.last_row);
    if (!r.located) it->unlocated += static_cast<int>(unit->constraints.size());
    it->members.push_back(unit);
  }
  for (const Pair& p : pairs) {
    for (ConstraintUnit* unit : p.members) {
      SetAlongShare(unit, unit->revisit.located ? static_cast<int>(unit->constraints.size())
                                                : p.unlocated);
    }
  }
  return static_cast<int>(pairs.size());
}

namespace {

// The correction delta of a pass pair's median offsets that the summed likelihoods locate
// (+-half_width), or nullopt: fewer than two revisits compared, the minimum on the window's
// boundary or flat, or its std (the spread of exp(-L), at least the curvature's) too wide for
// the narrow search that follows.
std::optional<int> JointCorrection(const std::vector<std::vector<double>>& costs, int half_width,
                                   double max_std_rows) {
  if (costs.size() < 2) return std::nullopt;
  const int count = 2 * half_width + 1;
  std::vector<double> sum(count, 0.0);
  for (const std::vector<double>& c : costs) {
    for (int k = 0; k < count; ++k) sum[k] += c[k];
  }
  const int k = static_cast<int>(std::min_element(sum.begin(), sum.end()) - sum.begin());
  if (!(k > 0 && k + 1 < count)) return std::nullopt;
  const double curvature = sum[k - 1] - 2.0 * sum[k] + sum[k + 1];
  if (!(curvature > 0.0)) return std::nullopt;
  const double variance = std::max(LikelihoodSpread(sum, k), 1.0 / curvature);
  if (!(std::sqrt(variance) <= max_std_rows)) return std::nullopt;
  return k - half_width;
}

}  // namespace

int SearchPassPairs(const std::vector<common::LoopClosure>& closures,
                    const std::vector<RevisitSpan>& spans, const std::vector<common::DrRow>& rows,
                    const RevisitModelOptions& options, const std::vector<ConstraintUnit*>& units) {
  // The pass pairs of the revisits that were compared, by the closures' (the particle's) offsets.
  struct Pair {
    int last_row;
    double offset;
    std::vector<int> members;
  };
  std::vector<Pair> pairs;
  for (size_t u = 0; u < units.size() && u < spans.size(); ++u) {
    if (units[u] == nullptr || !units[u]->revisit.compared) continue;
    const RevisitEstimate& r = units[u]->revisit;
    const auto joins = [&r](const Pair& p) {
      return ContinuesPassPair(r.first_row, r.initial_offset_rows, p.last_row, p.offset);
    };
    auto it = std::find_if(pairs.rbegin(), pairs.rend(), joins);
    if (it == pairs.rend()) {
      pairs.push_back({r.last_row, r.initial_offset_rows, {}});
      it = pairs.rbegin();
    }
    it->last_row = std::max(it->last_row, r.last_row);
    it->members.push_back(static_cast<int>(u));
  }
  int taken = 0;
  for (const Pair& pair : pairs) {
    const auto unsettled = [&units](int u) {
      return !units[u]->revisit.located || units[u]->revisit.inconsistent;
    };
    if (std::none_of(pair.members.begin(), pair.members.end(), unsettled)) continue;
    const int half_width = static_cast<int>(std::lround(
        std::clamp(options.lag_fraction * pair.offset, double(options.min_lag_rows),
                   double(kPairSearchFactor * std::max(options.min_lag_rows,
                                                       options.max_lag_rows)))));
    std::vector<std::vector<double>> costs;
    for (int u : pair.members) {
      std::vector<double> c = OffsetLikelihood(closures, spans[u], rows, options, half_width);
      if (!c.empty()) costs.push_back(std::move(c));
    }
    const std::optional<int> delta =
        JointCorrection(costs, half_width, options.min_lag_rows / 3.0);
    if (!delta) continue;
    for (int u : pair.members) {
      if (!unsettled(u)) continue;
      ConstraintUnit* unit = units[u];
      RevisitEstimate again =
          EstimateRevisitAt(closures, spans[u], rows, options,
                            unit->revisit.initial_offset_rows + *delta, options.min_lag_rows);
      if (!again.located || again.inconsistent) continue;
      again.pair_located = true;
      unit->revisit = std::move(again);
      unit->constraints.clear();
      for (const RevisitConstraint& rc : unit->revisit.constraints) {
        unit->constraints.push_back(rc.constraint);
      }
      unit->snapped.assign(unit->constraints.size(), SnappedConstraint{});
      unit->rejected.assign(unit->constraints.size(), false);
      unit->along_share = 0;
      unit->max_row = -1;
      for (const auto& c : unit->constraints) {
        unit->max_row = std::max({unit->max_row, c.from, c.to});
      }
      ++taken;
    }
  }
  return taken;
}

}  // namespace wheelslam::backend
