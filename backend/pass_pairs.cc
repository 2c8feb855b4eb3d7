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

// The units `include(u)` admits grouped into pass pairs, in the order of their first closure
// (indices into `units`): a revisit joins the latest pair it continues (ContinuesPassPair), by
// `offset(revisit)` (its estimate, or the particle's own), in the same drive (`drive_starts`:
// each later drive's first row, ascending; a joint solve's).
template <typename Include, typename Offset>
std::vector<std::vector<int>> GroupPassPairs(const std::vector<ConstraintUnit*>& units,
                                             const std::vector<int>& drive_starts, Include include,
                                             Offset offset) {
  struct Pair {
    int last_row;
    double offset;
    std::vector<int> members;
  };
  std::vector<Pair> pairs;
  for (int u = 0; u < static_cast<int>(units.size()); ++u) {
    if (!include(u)) continue;
    const RevisitEstimate& r = units[u]->revisit;
    const double d = offset(r);
    const auto joins = [&](const Pair& p) {
      return ContinuesPassPair(r.first_row, d, p.last_row, p.offset) &&
             DriveIndex(drive_starts, r.first_row) == DriveIndex(drive_starts, p.last_row);
    };
    auto it = std::find_if(pairs.rbegin(), pairs.rend(), joins);
    if (it == pairs.rend()) {
      pairs.push_back({r.last_row, d, {}});
      it = pairs.rbegin();
    }
    it->last_row = std::max(it->last_row, r.last_row);
    it->members.push_back(u);
  }
  std::vector<std::vector<int>> out;
  out.reserve(pairs.size());
  for (Pair& p : pairs) out.push_back(std::move(p.members));
  return out;
}

}  // namespace

bool ContinuesPassPair(int row, double offset_rows, int pair_last_row, double pair_offset_rows) {
  return row - pair_last_row <= kPassPairGapRows &&
         std::abs(offset_rows - pair_offset_rows) <= std::max(12.0, 0.02 * pair_offset_rows);
}

int ShareFallbackAlongErrors(const std::vector<ConstraintUnit*>& units,
                             const std::vector<int>& drive_starts) {
  const std::vector<std::vector<int>> pairs = GroupPassPairs(
      units, drive_starts,
      [&units](int u) { return units[u] != nullptr && !units[u]->constraints.empty(); },
      [](const RevisitEstimate& r) { return r.offset_rows; });
  for (const std::vector<int>& members : pairs) {
    int unlocated = 0;
    for (int u : members) {
      if (!units[u]->revisit.located) unlocated += static_cast<int>(units[u]->constraints.size());
    }
    for (int u : members) {
      ConstraintUnit* unit = units[u];
      SetAlongShare(unit, unit->revisit.located ? static_cast<int>(unit->constraints.size())
                                                : unlocated);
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
  const std::vector<std::vector<int>> pairs = GroupPassPairs(
      units, options.prior_map_starts,
      [&](int u) {
        return u < static_cast<int>(spans.size()) && units[u] != nullptr &&
               units[u]->revisit.compared;
      },
      [](const RevisitEstimate& r) { return r.initial_offset_rows; });
  const auto unsettled = [&units](int u) {
    return !units[u]->revisit.located || units[u]->revisit.inconsistent;
  };
  int taken = 0;
  for (const std::vector<int>& members : pairs) {
    if (std::none_of(members.begin(), members.end(), unsettled)) continue;
    const double pair_offset = units[members.front()]->revisit.initial_offset_rows;
    const int half_width = static_cast<int>(std::lround(
        std::clamp(options.lag_fraction * pair_offset, double(options.min_lag_rows),
                   double(kPairSearchFactor * std::max(options.min_lag_rows,
                                                       options.max_lag_rows)))));
    std::vector<std::vector<double>> costs;
    for (int u : members) {
      std::vector<double> c = OffsetLikelihood(closures, spans[u], rows, options, half_width);
      if (!c.empty()) costs.push_back(std::move(c));
    }
    const std::optional<int> delta =
        JointCorrection(costs, half_width, options.min_lag_rows / 3.0);
    if (!delta) continue;
    for (int u : members) {
      if (!unsettled(u)) continue;
      ConstraintUnit* unit = units[u];
      RevisitEstimate again =
          EstimateRevisitAt(closures, spans[u], rows, options,
                            unit->revisit.initial_offset_rows + *delta, options.min_lag_rows);
      if (!again.located || again.inconsistent) continue;
      again.pair_located = true;
      unit->SetRevisit(std::move(again));
      ++taken;
    }
  }
  return taken;
}

}  // namespace wheelslam::backend
