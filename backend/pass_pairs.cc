#include "backend/pass_pairs.h"

#include <algorithm>
#include <cmath>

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

}  // namespace wheelslam::backend
