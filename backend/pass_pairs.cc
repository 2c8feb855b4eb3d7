#include "backend/pass_pairs.h"

#include <algorithm>
#include <cmath>

#include "backend/se2_covariance.h"

namespace wheelslam::backend {
namespace {

// The unit's constraints with the cross-track variance counted `cross_share` times and, for a
// revisit whose offset the profiles did not locate, its along error `along_share` times.
void SetShares(ConstraintUnit* unit, int cross_share, int along_share, double cross_variance) {
  const int own = static_cast<int>(unit->constraints.size());
  const int cross_now = unit->cross_share > 0 ? unit->cross_share : own;
  const int along_now = unit->along_share > 0 ? unit->along_share : own;
  unit->cross_share = cross_share;
  unit->along_share = along_share;
  if (cross_share == cross_now && along_share == along_now) return;
  const bool has_along = unit->revisit.constraints.size() == unit->constraints.size();
  for (size_t j = 0; j < unit->constraints.size(); ++j) {
    Eigen::Matrix3d covariance = SymmetricInverse(unit->constraints[j].information);
    covariance(1, 1) += (cross_share - cross_now) * cross_variance;
    if (has_along) {
      covariance += (along_share - along_now) * unit->revisit.constraints[j].along_covariance;
    }
    unit->constraints[j].information = SymmetricInverse(covariance);
    unit->snapped[j].from_node_row = -1;
  }
}

}  // namespace

bool ContinuesPassPair(int row, double offset_rows, int pair_last_row, double pair_offset_rows) {
  return row - pair_last_row <= kPassPairGapRows &&
         std::abs(offset_rows - pair_offset_rows) <= std::max(12.0, 0.02 * pair_offset_rows);
}

int ShareErrorsByPassPair(const std::vector<ConstraintUnit*>& units, double cross_track_std_m) {
  struct Pair {
    int last_row;
    double offset;
    int constraints = 0, unlocated = 0;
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
      pairs.push_back({r.last_row, r.offset_rows, 0, 0, {}});
      it = pairs.rbegin();
    }
    it->last_row = std::max(it->last_row, r.last_row);
    const int count = static_cast<int>(unit->constraints.size());
    it->constraints += count;
    if (!r.located) it->unlocated += count;
    it->members.push_back(unit);
  }
  const double cross_variance = cross_track_std_m * cross_track_std_m;
  for (const Pair& p : pairs) {
    for (ConstraintUnit* unit : p.members) {
      const int own = static_cast<int>(unit->constraints.size());
      SetShares(unit, p.constraints, unit->revisit.located ? own : p.unlocated, cross_variance);
    }
  }
  return static_cast<int>(pairs.size());
}

}  // namespace wheelslam::backend
