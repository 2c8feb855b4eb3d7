#include "backend/loop_factors.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cstdint>
#include <tuple>

#include "common/angles.h"

namespace wheelslam::backend {
namespace {

using Fused = std::pair<common::Pose2, Eigen::Matrix3d>;

// The fused measurement and information of members (deviations from the first member's
// measurement, heading wrapped, information-weighted).
Fused Fuse(const std::vector<LoopMember>& members, const std::vector<int>& group) {
  const common::Pose2& z0 = members[group[0]].snapped().measurement;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (int j : group) {
    const SnappedConstraint& m = members[j].snapped();
    const Eigen::Vector3d d(m.measurement.north - z0.north, m.measurement.east - z0.east,
                            common::WrapAngle(m.measurement.heading - z0.heading));
    information += m.information;
    weighted += m.information * d;
  }
  const Eigen::Vector3d mean = information.ldlt().solve(weighted);
  return std::make_pair(common::Pose2{z0.north + mean.x(), z0.east + mean.y(),
                                      common::WrapAngle(z0.heading + mean.z())},
                        Eigen::Matrix3d(0.5 * (information + information.transpose())));
}

// r^T r of a member against a measurement, with the member's information.
double Deviation(const LoopMember& member, const common::Pose2& z) {
  const SnappedConstraint& m = member.snapped();
  const Eigen::Vector3d d(m.measurement.north - z.north, m.measurement.east - z.east,
                          common::WrapAngle(m.measurement.heading - z.heading));
  return d.dot(m.information * d);
}

class FactorAdder {
 public:
  FactorAdder(std::vector<LoopMember>* members, PoseGraph* graph)
      : members_(*members), graph_(*graph) {}

  void AddFused(const std::vector<int>& group, const Fused& fused, bool rejected) {
    common::RelativePoseConstraint g;
    g.from = members_[group[0]].from_node;
    g.to = members_[group[0]].to_node;
    g.is_loop = true;
    std::tie(g.measurement, g.information) = fused;
    const int factor = graph_.AddConstraint(g, rejected, static_cast<int>(group.size()));
    for (int j : group) members_[j].factor = factor;
  }
  void Add(const std::vector<int>& group, bool rejected) {
    AddFused(group, Fuse(members_, group), rejected);
  }

 private:
  std::vector<LoopMember>& members_;
  PoseGraph& graph_;
};

}  // namespace

std::vector<LoopMember> SnapLoopMembers(const std::vector<ConstraintUnit*>& units, bool wide,
                                        bool skip_rejected, double lane_width,
                                        SolveWindow* window) {
  const int spacing = window->spacing(), first_row = window->first_row();
  const bool windowed = window->windowed();
  std::vector<LoopMember> members;
  for (size_t u = 0; u < units.size(); ++u) {
    ConstraintUnit& unit = *units[u];
    // Nearest nodes are at most a spacing after a row: a unit ending that far before the
    // window's first free node touches none.
    if (windowed && unit.max_row + spacing <= first_row) continue;
    for (size_t p = 0; p < unit.constraints.size(); ++p) {
      const common::RelativePoseConstraint& c = unit.constraints[p];
      const int na_row = window->NearestNodeRow(c.from), nb_row = window->NearestNodeRow(c.to);
      if (na_row == nb_row) continue;
      if (windowed && na_row <= first_row && nb_row <= first_row) continue;  // both held
      if (skip_rejected && unit.rejected[p]) continue;
      SnappedConstraint& snapped = unit.snapped[p];
      if (snapped.from_node_row != na_row || snapped.to_node_row != nb_row ||
          snapped.lane_offset_m != unit.lane_offset_m || snapped.wide != wide) {
        // T_na_nb = T_na_a * T_a_b * T_b_nb, each with its covariance.
        UncertainPose2 z;
        z.pose = c.measurement;
        z.pose.east += unit.lane_offset_m;
        z.covariance = SymmetricInverse(c.information);
        if (wide) {
          const int share = unit.revisit.constraints[p].share;
          z.covariance(1, 1) += share * lane_width * lane_width;
        }
        snapped.lane_offset_m = unit.lane_offset_m;
        snapped.wide = wide;
        const UncertainPose2 moved = ComposeUncertain(
            ComposeUncertain(window->Odometry(na_row, c.from), z), window->Odometry(c.to, nb_row));
        snapped.from_node_row = na_row;
        snapped.to_node_row = nb_row;
        snapped.measurement = moved.pose;
        snapped.information = SymmetricInverse(moved.covariance);
      }
      members.push_back({&unit, static_cast<int>(p), window->NodeIndex(na_row),
                         window->NodeIndex(nb_row), unit.rejected[p], static_cast<int>(u)});
    }
  }
  return members;
}

int AddLoopFactors(bool fuse, double rejection_chi2, std::vector<LoopMember>* members_in,
                   PoseGraph* graph) {
  std::vector<LoopMember>& members = *members_in;
  FactorAdder add(members_in, graph);
  // Members ordered by node pair, then by their own order (deterministic).
  std::vector<std::pair<uint64_t, int>> order(members.size());
  for (size_t j = 0; j < members.size(); ++j) {
    order[j] = {(static_cast<uint64_t>(members[j].from_node) << 32) |
                    static_cast<uint32_t>(members[j].to_node),
                static_cast<int>(j)};
  }
  std::sort(order.begin(), order.end());
  const int num_factors_before = graph->num_constraints();
  std::vector<int> group, agreeing;
  for (size_t begin = 0; begin < order.size();) {
    size_t end = begin;
    while (end < order.size() && order[end].first == order[begin].first) ++end;
    group.clear();
    for (size_t k = begin; k < end; ++k) {
      const int j = order[k].second;
      if (members[j].was_rejected || !fuse) {
        add.Add({j}, members[j].was_rejected);
      } else {
        group.push_back(j);
      }
    }
    if (group.size() > 1) {
      // One pass of the consistency check against the group's fused mean.
      const Fused fused = Fuse(members, group);
      agreeing.clear();
      for (int j : group) {
        if (Deviation(members[j], fused.first) > rejection_chi2) {
          add.Add({j}, false);
        } else {
          agreeing.push_back(j);
        }
      }
      if (agreeing.size() == group.size()) {
        add.AddFused(group, fused, false);
      } else if (!agreeing.empty()) {
        add.Add(agreeing, false);
      }
    } else if (group.size() == 1) {
      add.Add(group, false);
    }
    begin = end;
  }
  return graph->num_constraints() - num_factors_before;
}

}  // namespace wheelslam::backend
