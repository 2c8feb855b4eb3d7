#include "backend/lane_stage.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace wheelslam::backend {
namespace {

// Cross-track residual of a member's constraint at the node poses `at` (its rows placed along
// the odometry from their nodes), and its gradient with respect to the two nodes' poses.
double CrossResidual(const SolveWindow& window, const std::vector<common::Pose2>& at,
                     const LoopMember& m, Eigen::Matrix<double, 6, 1>* gradient) {
  const common::RelativePoseConstraint& c = m.constraint();
  const common::Pose2& na = at[m.from_node];
  const common::Pose2& nb = at[m.to_node];
  const common::Pose2 from =
      common::Compose(na, window.Odometry(window.RowOfNode(m.from_node), c.from).pose);
  const common::Pose2 to =
      common::Compose(nb, window.Odometry(window.RowOfNode(m.to_node), c.to).pose);
  if (gradient != nullptr) {
    // d/d(node a, node b) of the east component of Between(a, b), a stand-in for the rows'.
    const double sa = std::sin(na.heading), ca = std::cos(na.heading);
    const double dn = nb.north - na.north, de = nb.east - na.east;
    *gradient << sa, -ca, -(ca * dn + sa * de), -sa, ca, 0.0;
  }
  return common::Between(from, to).east - c.measurement.east;
}

// The members of each unit in a stage.
std::vector<std::vector<int>> MembersOfUnits(const StageResult& stage, size_t num_units) {
  std::vector<std::vector<int>> of_unit(num_units);
  for (size_t j = 0; j < stage.members.size(); ++j) {
    of_unit[stage.members[j].unit_index].push_back(j);
  }
  return of_unit;
}

// The mean cross residual of some of a stage's members at `at`.
double MeanCrossResidual(const SolveWindow& window, const StageResult& stage,
                         const std::vector<common::Pose2>& at, const std::vector<int>& own) {
  double sum = 0.0;
  for (int j : own) sum += CrossResidual(window, at, stage.members[j], nullptr);
  return sum / own.size();
}

// The cross-track std of a member's constraint alone.
double CrossStd(const LoopMember& m) {
  return m.unit->revisit.constraints[m.pair].marginal_std.y();
}

class LaneChoice {
 public:
  explicit LaneChoice(const LaneOptions& options)
      : width_(options.lane_width_m),
        // -2 log of the prior odds: (1 - p) for the same lane, p / 2 for either neighbour.
        penalty_(2.0 * std::log(2.0 * (1.0 - options.lane_change_probability) /
                                options.lane_change_probability)) {}

  // The max-mixture's cost of a lane offset for a mean cross residual e of that variance.
  double Cost(double e, double offset, double variance) const {
    return (e - offset) * (e - offset) / variance + (offset != 0.0 ? penalty_ : 0.0);
  }
  // The offset of least cost: the own lane or a neighbour.
  double Best(double e, double variance) const {
    double best_cost = Cost(e, 0.0, variance), best_offset = 0.0;
    for (const double offset : {-width_, width_}) {
      const double cost = Cost(e, offset, variance);
      if (cost < best_cost) {
        best_cost = cost;
        best_offset = offset;
      }
    }
    return best_offset;
  }
  double width() const { return width_; }

 private:
  double width_, penalty_;
};

// Candidates: units whose mean cross residual at the wide solution is nearer a neighbouring lane
// than their own. For each, the solution's uncertainty of that offset (joint covariance of one
// member's nodes) decides how much the residual says: a graph that barely knows where the two
// passes lie relative to each other cannot tell a lane from drift.
void ChooseLanes(const LaneChoice& choice, const StageResult& wide_stage, GraphStages* stages) {
  const std::vector<common::Pose2> wide = wide_stage.graph->poses();
  std::vector<int> candidate_units;
  std::vector<double> mean_residual;
  std::vector<std::pair<int, int>> pairs;
  std::vector<LoopMember> representative;
  const std::vector<std::vector<int>> of_unit =
      MembersOfUnits(wide_stage, stages->setup().units.size());
  for (size_t u = 0; u < of_unit.size(); ++u) {
    const std::vector<int>& own = of_unit[u];
    if (own.empty()) continue;
    const double e = MeanCrossResidual(stages->window(), wide_stage, wide, own);
    if (std::abs(e) < 0.5 * choice.width()) continue;
    const LoopMember& middle = wide_stage.members[own[own.size() / 2]];
    candidate_units.push_back(static_cast<int>(u));
    mean_residual.push_back(e);
    representative.push_back(middle);
    pairs.emplace_back(middle.from_node, middle.to_node);
  }
  if (candidate_units.empty()) return;
  // The joint covariances of the candidates' node pairs at the wide solution (a graph without
  // the rejected loops).
  const StageResult covariance = stages->Run(true, wide, pairs, StageMode::kCovariance);
  const std::vector<Eigen::Matrix<double, 6, 6>>& joint = covariance.graph->joint_covariances();
  for (size_t q = 0; q < candidate_units.size(); ++q) {
    const LoopMember& m = representative[q];
    Eigen::Matrix<double, 6, 1> g;
    CrossResidual(stages->window(), wide, m, &g);
    const double predicted = joint.size() == pairs.size() ? g.dot(joint[q] * g) : 0.0;
    const double sigma = CrossStd(m);
    const double variance = sigma * sigma + std::max(predicted, 0.0);
    stages->units()[candidate_units[q]]->lane_offset_m = choice.Best(mean_residual[q], variance);
  }
}

// The max-mixture's choice again at the solution: a unit taken a lane aside goes back to its own
// lane where the solution leaves its constraints nearer it (its own std, the same prior odds).
// Returns whether a choice changed.
bool VerifyLanes(const LaneChoice& choice, const StageResult& stage, GraphStages* stages) {
  const std::vector<common::Pose2> solved = stage.graph->poses();
  const std::vector<std::vector<int>> of_solved = MembersOfUnits(stage, stages->units().size());
  bool changed = false;
  for (size_t u = 0; u < of_solved.size(); ++u) {
    ConstraintUnit& unit = *stages->units()[u];
    const double offset = unit.lane_offset_m;
    const std::vector<int>& own = of_solved[u];
    if (offset == 0.0 || own.empty()) continue;
    const double e = MeanCrossResidual(stages->window(), stage, solved, own);
    const double sigma = CrossStd(stage.members[own[own.size() / 2]]);
    const double variance = sigma * sigma;
    if (choice.Cost(e, 0.0, variance) < choice.Cost(e, offset, variance)) {
      unit.lane_offset_m = 0.0;
      changed = true;
    }
  }
  return changed;
}

}  // namespace

StageResult SolveWithLanes(const LaneOptions& options, const std::vector<common::Pose2>& initial,
                           GraphStages* stages) {
  const LaneChoice choice(options);
  const StageResult wide = stages->Run(true, initial, {});
  ChooseLanes(choice, wide, stages);
  StageResult result = stages->Run(false, wide.graph->poses(), {});
  for (int round = 0; options.verify && round < 3; ++round) {
    if (!VerifyLanes(choice, result, stages)) break;
    result = stages->Run(false, result.graph->poses(), {});
  }
  return result;
}

}  // namespace wheelslam::backend
