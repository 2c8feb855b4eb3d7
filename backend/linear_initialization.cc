#include "backend/linear_initialization.h"

#include <Eigen/LU>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <deque>
#include <stdexcept>

#include "common/angles.h"

namespace wheelslam::backend {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

// Adds w (x_b - x_a - target)^2 in `dims` coordinates (x of node i at index[i] * dims + d,
// fixed nodes at value `fixed_value`) to the normal equations A x = b.
void AddDifference(int a, int b, const Eigen::MatrixXd& w, const Eigen::VectorXd& target,
                   const std::vector<int>& index, const std::vector<Eigen::VectorXd>& fixed_value,
                   Triplets* a_triplets, Eigen::VectorXd* rhs) {
  const int dims = static_cast<int>(target.size());
  // Residual r = x_b - x_a - target = J x + c with the fixed nodes' values in c.
  Eigen::VectorXd c = -target;
  if (index[b] < 0) c += fixed_value[b];
  if (index[a] < 0) c -= fixed_value[a];
  const int nodes[2] = {a, b};
  const double signs[2] = {-1.0, 1.0};
  for (int p = 0; p < 2; ++p) {
    if (index[nodes[p]] < 0) continue;
    for (int q = 0; q < 2; ++q) {
      if (index[nodes[q]] < 0) continue;
      for (int i = 0; i < dims; ++i) {
        for (int j = 0; j < dims; ++j) {
          a_triplets->emplace_back(index[nodes[p]] * dims + i, index[nodes[q]] * dims + j,
                                   signs[p] * signs[q] * w(i, j));
        }
      }
    }
    rhs->segment(index[nodes[p]] * dims, dims) -= signs[p] * (w * c);
  }
}

Eigen::VectorXd SolveNormal(int size, const Triplets& triplets, const Eigen::VectorXd& rhs) {
  Eigen::SparseMatrix<double> a(size, size);
  a.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(a);
  if (ldlt.info() != Eigen::Success) {
    throw std::runtime_error("LinearInitialization: singular normal equations");
  }
  return ldlt.solve(rhs);
}

}  // namespace

std::vector<common::Pose2> LinearInitialization(
    const std::vector<common::Pose2>& initial, const std::vector<bool>& fixed,
    const std::vector<common::RelativePoseConstraint>& constraints, const std::vector<bool>& use) {
  const int n = static_cast<int>(initial.size());
  std::vector<common::Pose2> out = initial;
  // Unwrapped headings of the guess along a spanning tree from the fixed nodes, odometry
  // first: between consecutive rows the guess turns by far less than half a turn, so wrapping
  // its difference loses no turn; a loop edge between far-apart nodes would.
  std::vector<std::vector<std::pair<int, int>>> edges(n);  // (neighbour, constraint)
  for (size_t k = 0; k < constraints.size(); ++k) {
    if (!use[k]) continue;
    edges[constraints[k].from].emplace_back(constraints[k].to, static_cast<int>(k));
    edges[constraints[k].to].emplace_back(constraints[k].from, static_cast<int>(k));
  }
  std::vector<double> unwrapped(n, 0.0);
  std::vector<bool> reached(n, false);
  for (int i = 0; i < n; ++i) {
    if (fixed[i]) {
      reached[i] = true;
      unwrapped[i] = initial[i].heading;
    }
  }
  // First over odometry only, then from every node reached so far over loops too.
  for (const bool loops : {false, true}) {
    std::deque<int> frontier;
    for (int i = 0; i < n; ++i) {
      if (reached[i]) frontier.push_back(i);
    }
    while (!frontier.empty()) {
      const int a = frontier.front();
      frontier.pop_front();
      for (const auto& [b, k] : edges[a]) {
        if (reached[b] || (constraints[k].is_loop && !loops)) continue;
        reached[b] = true;
        unwrapped[b] = unwrapped[a] + common::WrapAngle(initial[b].heading - initial[a].heading);
        frontier.push_back(b);
      }
    }
  }
  std::vector<int> index(n, -1);
  int num_free = 0;
  for (int i = 0; i < n; ++i) {
    if (reached[i] && !fixed[i]) index[i] = num_free++;
  }
  if (num_free == 0) return out;

  // Marginal covariances of the measurements (heading variance, translation block).
  std::vector<Eigen::Matrix3d> covariance(constraints.size());
  for (size_t k = 0; k < constraints.size(); ++k) {
    if (use[k]) covariance[k] = constraints[k].information.inverse();
  }

  // Headings: each relative heading unwrapped by the guess's turning between its nodes.
  std::vector<Eigen::VectorXd> fixed_heading(n, Eigen::VectorXd::Zero(1));
  for (int i = 0; i < n; ++i) fixed_heading[i](0) = unwrapped[i];
  Triplets triplets;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(num_free);
  for (size_t k = 0; k < constraints.size(); ++k) {
    const common::RelativePoseConstraint& c = constraints[k];
    if (!use[k] || !reached[c.from] || !reached[c.to]) continue;
    const double turn = unwrapped[c.to] - unwrapped[c.from];
    const double z = c.measurement.heading;
    const double target = z + common::kTwoPi * std::round((turn - z) / common::kTwoPi);
    Eigen::MatrixXd w(1, 1);
    w(0, 0) = 1.0 / covariance[k](2, 2);
    AddDifference(c.from, c.to, w, Eigen::VectorXd::Constant(1, target), index, fixed_heading,
                  &triplets, &rhs);
  }
  const Eigen::VectorXd heading = SolveNormal(num_free, triplets, rhs);
  std::vector<double> theta = unwrapped;
  for (int i = 0; i < n; ++i) {
    if (index[i] >= 0) theta[i] = heading(index[i]);
  }

  // Positions given the headings: p_b - p_a = R(theta_a) t, weighted by R W R^T.
  std::vector<Eigen::VectorXd> fixed_position(n, Eigen::VectorXd::Zero(2));
  for (int i = 0; i < n; ++i) fixed_position[i] << initial[i].north, initial[i].east;
  triplets.clear();
  rhs = Eigen::VectorXd::Zero(2 * num_free);
  for (size_t k = 0; k < constraints.size(); ++k) {
    const common::RelativePoseConstraint& c = constraints[k];
    if (!use[k] || !reached[c.from] || !reached[c.to]) continue;
    const double ca = std::cos(theta[c.from]), sa = std::sin(theta[c.from]);
    Eigen::Matrix2d r;
    r << ca, -sa, sa, ca;
    const Eigen::Vector2d t(c.measurement.north, c.measurement.east);
    const Eigen::Matrix2d w = r * covariance[k].topLeftCorner<2, 2>().inverse() * r.transpose();
    AddDifference(c.from, c.to, w, r * t, index, fixed_position, &triplets, &rhs);
  }
  const Eigen::VectorXd position = SolveNormal(2 * num_free, triplets, rhs);
  for (int i = 0; i < n; ++i) {
    if (index[i] < 0) continue;
    out[i] = {position(2 * index[i]), position(2 * index[i] + 1), common::WrapAngle(theta[i])};
  }
  return out;
}

}  // namespace wheelslam::backend
