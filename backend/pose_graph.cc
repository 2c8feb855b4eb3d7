#include "backend/pose_graph.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "backend/angle_manifold.h"
#include "backend/linear_initialization.h"
#include "backend/relative_pose_cost.h"
#include "common/error.h"

namespace wheelslam::backend {
PoseGraph::PoseGraph(const PoseGraphOptions& options) : options_(options) { options_.Validate(); }

int PoseGraph::AddNode(const common::Pose2& initial_guess) {
  poses_.push_back(
      {initial_guess.north, initial_guess.east, common::WrapAngle(initial_guess.heading)});
  fixed_.push_back(poses_.size() == 1);
  return num_nodes() - 1;
}

void PoseGraph::SetFixed(int node, bool fixed) { fixed_.at(node) = fixed; }

void PoseGraph::SetPose(int node, const common::Pose2& pose) {
  poses_.at(node) = {pose.north, pose.east, common::WrapAngle(pose.heading)};
}

common::Pose2 PoseGraph::pose(int node) const {
  return {poses_[node][0], poses_[node][1], poses_[node][2]};
}

std::vector<common::Pose2> PoseGraph::poses() const {
  std::vector<common::Pose2> out(num_nodes());
  for (int i = 0; i < num_nodes(); ++i) out[i] = pose(i);
  return out;
}

int PoseGraph::AddConstraint(const common::RelativePoseConstraint& c, bool rejected,
                             int multiplicity) {
  const auto describe = [&c] {
    return "constraint " + std::to_string(c.from) + " -> " + std::to_string(c.to) + ": ";
  };
  if (c.from < 0 || c.from >= num_nodes() || c.to < 0 || c.to >= num_nodes()) {
    throw common::DataError(describe() + "unknown node (the graph has " +
                            std::to_string(num_nodes()) + ")");
  }
  if (c.from == c.to) throw common::DataError(describe() + "a constraint needs two nodes");
  if (multiplicity < 1) throw common::DataError(describe() + "multiplicity must be >= 1");
  const common::Pose2& z = c.measurement;
  if (!std::isfinite(z.north) || !std::isfinite(z.east) || !std::isfinite(z.heading)) {
    throw common::DataError(describe() + "non-finite measurement");
  }
  Eigen::Matrix3d upper;
  if (!UpperCholesky(c.information, &upper)) {
    throw common::DataError(describe() + "information matrix is not symmetric positive definite");
  }
  constraints_.push_back(c);
  sqrt_information_.push_back(upper);
  results_.emplace_back();
  initially_rejected_.push_back(rejected && c.is_loop);
  multiplicity_.push_back(c.is_loop ? multiplicity : 1);
  couplings_.emplace_back();
  return num_constraints() - 1;
}

int PoseGraph::AddScalar(double initial_value) {
  if (!std::isfinite(initial_value)) throw common::DataError("scalar state: non-finite value");
  scalars_.push_back(initial_value);
  considered_.push_back(false);
  return num_scalars() - 1;
}

void PoseGraph::SetScalarConsidered(int scalar, bool considered) {
  considered_.at(scalar) = considered;
}

void PoseGraph::CoupleScalar(int constraint, int scalar, const Eigen::Vector3d& jacobian) {
  if (constraint < 0 || constraint >= num_constraints() || scalar < 0 || scalar >= num_scalars()) {
    throw common::DataError("scalar coupling: unknown constraint " + std::to_string(constraint) +
                            " or state " + std::to_string(scalar));
  }
  if (constraints_[constraint].is_loop) {
    throw common::DataError("scalar coupling: constraint " + std::to_string(constraint) +
                            " is a loop");
  }
  if (!jacobian.allFinite()) throw common::DataError("scalar coupling: non-finite Jacobian");
  std::vector<Coupling>& list = couplings_[constraint];
  for (Coupling& c : list) {
    if (c.scalar == scalar) {
      c.jacobian += jacobian;
      return;
    }
  }
  list.push_back({scalar, jacobian});
}

void PoseGraph::AddScalarFactor(int a, int b, double phi, double std, int mean) {
  if (a >= num_scalars() || b < 0 || b >= num_scalars() || a == b || mean >= num_scalars() ||
      (mean >= 0 && (mean == a || mean == b))) {
    throw common::DataError("scalar factor: unknown states " + std::to_string(a) + ", " +
                            std::to_string(b));
  }
  if (!(std > 0.0) || !std::isfinite(std) || !std::isfinite(phi)) {
    throw common::DataError("scalar factor: std must be finite and > 0");
  }
  scalar_factors_.push_back({a < 0 ? -1 : a, b, phi, std, mean < 0 ? -1 : mean});
}

Eigen::Vector3d PoseGraph::Error(int k) const {
  const common::RelativePoseConstraint& c = constraints_[k];
  if (couplings_[k].empty()) {
    return RelativePoseCost::Error(poses_[c.from].data(), poses_[c.to].data(), c.measurement);
  }
  return RelativePoseCost::Error(poses_[c.from].data(), poses_[c.to].data(),
                                 EffectiveMeasurement(k));
}

void PoseGraph::InitializeLinear() {
  std::vector<common::Pose2> guess;
  guess.reserve(poses_.size());
  for (const auto& p : poses_) guess.push_back({p[0], p[1], p[2]});
  std::vector<common::RelativePoseConstraint> effective = constraints_;
  std::vector<bool> use(constraints_.size());
  for (size_t k = 0; k < constraints_.size(); ++k) {
    effective[k].measurement = EffectiveMeasurement(static_cast<int>(k));
    use[k] = !initially_rejected_[k];
  }
  const std::vector<common::Pose2> solved = LinearInitialization(guess, fixed_, effective, use);
  for (size_t i = 0; i < poses_.size(); ++i) {
    poses_[i] = {solved[i].north, solved[i].east, solved[i].heading};
  }
}

common::Pose2 PoseGraph::EffectiveMeasurement(int k) const {
  common::Pose2 z = constraints_[k].measurement;
  for (const Coupling& c : couplings_[k]) {
    z.north += c.jacobian.x() * scalars_[c.scalar];
    z.east += c.jacobian.y() * scalars_[c.scalar];
    z.heading += c.jacobian.z() * scalars_[c.scalar];
  }
  z.heading = common::WrapAngle(z.heading);
  return z;
}

PoseGraphSummary PoseGraph::Solve() {
  const auto start = std::chrono::steady_clock::now();
  PoseGraphSummary summary;

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  // Rejections are rare: linear-time removal beats maintaining a hash set on every solve.
  problem_options.enable_fast_removal = false;
  // Every block is built here from validated input (AddConstraint); Ceres's per-block checks
  // (aliasing, sizes) cost a measurable share of a Smoother re-solve.
  problem_options.disable_all_safety_checks = true;
  ceres::Problem problem(problem_options);
  Pose2Manifold pose_manifold;
  // One loss per multiplicity n (the scale of n fused loops is n times larger on the r^T r
  // axis); wrappers let the graduated stages change the scale between solves.
  const bool has_loss = options_.loop_loss != LossKind::kNone;
  // The scale parameter of the loss for r^T r widened by `factor`: Phi * factor for DCS,
  // a * sqrt(factor) for Huber and Cauchy (whose a^2 is the scale on r^T r).
  const auto scale_for = [this](double factor) {
    return options_.loop_loss == LossKind::kDcs ? options_.loop_loss_scale * factor
                                                : options_.loop_loss_scale * std::sqrt(factor);
  };
  std::map<int, std::unique_ptr<ceres::LossFunctionWrapper>> losses;
  const auto loss_of = [&](int n) -> ceres::LossFunctionWrapper* {
    std::unique_ptr<ceres::LossFunctionWrapper>& loss = losses[n];
    if (!loss) {
      loss = std::make_unique<ceres::LossFunctionWrapper>(
          MakeLoss(options_.loop_loss, scale_for(n)).release(), ceres::TAKE_OWNERSHIP);
    }
    return loss.get();
  };

  for (int i = 0; i < num_nodes(); ++i) {
    problem.AddParameterBlock(poses_[i].data(), 3, &pose_manifold);
    if (fixed_[i]) problem.SetParameterBlockConstant(poses_[i].data());
  }
  for (size_t k = 0; k < scalars_.size(); ++k) {
    problem.AddParameterBlock(&scalars_[k], 1);
    if (considered_[k]) problem.SetParameterBlockConstant(&scalars_[k]);
  }
  for (const ScalarFactor& f : scalar_factors_) {
    if (f.mean >= 0 && f.a < 0) {
      // A prior of x_b about the mean: (x_b - 1 x_m) / std.
      problem.AddResidualBlock(new ScalarStepCost(1.0, f.std), nullptr, &scalars_[f.mean],
                               &scalars_[f.b]);
    } else if (f.mean >= 0) {
      problem.AddResidualBlock(new ScalarStepAboutMeanCost(f.phi, f.std), nullptr,
                               &scalars_[f.a], &scalars_[f.b], &scalars_[f.mean]);
    } else if (f.a < 0) {
      problem.AddResidualBlock(new ScalarPriorCost(f.std), nullptr, &scalars_[f.b]);
    } else {
      problem.AddResidualBlock(new ScalarStepCost(f.phi, f.std), nullptr, &scalars_[f.a],
                               &scalars_[f.b]);
    }
  }
  std::vector<ceres::ResidualBlockId> blocks(num_constraints(), nullptr);
  const auto add_block = [&](int k) {
    const common::RelativePoseConstraint& c = constraints_[k];
    if (!couplings_[k].empty()) {
      // Odometry (never robust) whose measurement moves with scalar states.
      std::vector<Eigen::Vector3d> jacobians;
      std::vector<double*> blocks_of{poses_[c.from].data(), poses_[c.to].data()};
      for (const Coupling& coupling : couplings_[k]) {
        jacobians.push_back(coupling.jacobian);
        blocks_of.push_back(&scalars_[coupling.scalar]);
      }
      blocks[k] = problem.AddResidualBlock(
          new CoupledRelativePoseCost(c.measurement, sqrt_information_[k], std::move(jacobians)),
          nullptr, blocks_of);
      return;
    }
    blocks[k] =
        problem.AddResidualBlock(new RelativePoseCost(c.measurement, sqrt_information_[k]),
                                 c.is_loop && has_loss ? loss_of(multiplicity_[k]) : nullptr,
                                 poses_[c.from].data(), poses_[c.to].data());
  };
  for (int k = 0; k < num_constraints(); ++k) {
    results_[k] = ConstraintResult();
    results_[k].rejected = options_.reject_outliers && initially_rejected_[k];
    if (!results_[k].rejected) add_block(k);
  }

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.max_num_iterations = options_.max_iterations;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  solver_options.num_threads = options_.num_threads;
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;

  const auto chi2_of = [&](int k) { return (sqrt_information_[k] * Error(k)).squaredNorm(); };

  // Graduated stages: scale * mu with mu from (quantile of the initial loop chi2) / scale down
  // to 1. The scale enters the loss as Phi (dcs) or a^2 (cauchy), so both widen by mu on the
  // r^T r axis.
  const bool graduated = options_.graduated && (options_.loop_loss == LossKind::kDcs ||
                                                options_.loop_loss == LossKind::kCauchy);
  double mu = 1.0;
  if (graduated) {
    const double scale2 = options_.loop_loss == LossKind::kDcs
                              ? options_.loop_loss_scale
                              : options_.loop_loss_scale * options_.loop_loss_scale;
    std::vector<double> chi2;
    for (int k = 0; k < num_constraints(); ++k) {
      if (constraints_[k].is_loop && !results_[k].rejected) {
        chi2.push_back(chi2_of(k) / multiplicity_[k]);
      }
    }
    if (!chi2.empty()) {
      const size_t q = std::min(
          chi2.size() - 1, static_cast<size_t>(std::ceil(options_.gnc_quantile * chi2.size())) - 1);
      std::nth_element(chi2.begin(), chi2.begin() + q, chi2.end());
      mu = std::max(1.0, chi2[q] / scale2);
    }
  }
  const auto set_scale = [&](double m) {
    for (auto& [n, loss] : losses) {
      loss->Reset(MakeLoss(options_.loop_loss, scale_for(m * n)).release(), ceres::TAKE_OWNERSHIP);
    }
  };
  if (mu > 1.0) {
    // The cost of the initial guess under the final loss, before the stages move it.
    double cost = 0.0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    summary.initial_cost = cost;
  }
  const bool initial_cost_from_first_round = mu <= 1.0;
  while (mu > 1.0) {
    set_scale(mu);
    ceres::Solver::Options stage_options = solver_options;
    stage_options.max_num_iterations = options_.gnc_stage_iterations;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(stage_options, &problem, &ceres_summary);
    summary.iterations += ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
    ++summary.stages;
    mu = std::max(1.0, mu / options_.gnc_factor);
  }
  if (graduated) set_scale(1.0);
  ++summary.stages;

  // Solve-and-reject rounds. A round that changes the loop set only decides the next round's
  // set: it converges to intermediate_function_tolerance, and the solution of the final set to
  // function_tolerance (its set checked once more while rounds are left). When the rounds run
  // out with the set still changing, one more solve without a check: the output is always the
  // minimum of the loops it reports as in.
  const int rounds = options_.reject_outliers ? options_.max_rejection_rounds : 1;
  const double tight = options_.function_tolerance;
  const double coarse = std::max(tight, options_.intermediate_function_tolerance);
  bool tight_next = !options_.reject_outliers || coarse == tight;
  bool done = false;  // the last solve was tight and left the set as it was
  const auto solve = [&](bool first) {
    solver_options.function_tolerance = tight_next ? tight : coarse;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver_options, &problem, &ceres_summary);
    if (first && initial_cost_from_first_round) summary.initial_cost = ceres_summary.initial_cost;
    summary.final_cost = ceres_summary.final_cost;
    summary.iterations += ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
    summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
    summary.message = ceres_summary.message;
  };
  for (int round = 0; round < rounds; ++round) {
    const bool was_tight = tight_next;
    solve(round == 0);
    summary.rounds = round + 1;
    if (!options_.reject_outliers) {
      done = true;
      break;
    }
    // Reject what disagrees; take back loops rejected before this Solve() that now agree (a
    // loop rejected in this Solve() stays out, so the rounds cannot oscillate).
    int changes = 0;
    for (int k = 0; k < num_constraints(); ++k) {
      if (!constraints_[k].is_loop) continue;
      const double chi2 = chi2_of(k);
      const double gate = options_.rejection_chi2 * multiplicity_[k];
      if (!results_[k].rejected && chi2 > gate) {
        results_[k].rejected = true;
        problem.RemoveResidualBlock(blocks[k]);
        blocks[k] = nullptr;
        ++changes;
      } else if (results_[k].rejected && initially_rejected_[k] && chi2 <= gate) {
        results_[k].rejected = false;
        initially_rejected_[k] = false;
        add_block(k);
        ++changes;
      }
    }
    if (changes == 0 && was_tight) {
      done = true;
      break;
    }
    // With the set changed the next round may stop early (unless both tolerances are one).
    tight_next = changes == 0 || coarse == tight;
  }
  if (!done) {
    tight_next = true;
    solve(false);
  }

  for (int k = 0; k < num_constraints(); ++k) {
    ConstraintResult& r = results_[k];
    summary.num_rejected += r.rejected ? 1 : 0;
    r.chi2 = chi2_of(k);
    r.weight = r.rejected ? 0.0
               : constraints_[k].is_loop
                   ? LossWeight(options_.loop_loss, scale_for(multiplicity_[k]), r.chi2)
                   : 1.0;
  }

  // Considered states count in the covariances (their blocks free, with their priors).
  if (options_.compute_covariance || !joint_pairs_.empty()) {
    for (size_t k = 0; k < scalars_.size(); ++k) {
      if (considered_[k]) problem.SetParameterBlockVariable(&scalars_[k]);
    }
  }
  covariances_.clear();
  if (options_.compute_covariance) {
    ceres::Covariance::Options covariance_options;
    covariance_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    covariance_options.algorithm_type = ceres::SPARSE_QR;
    covariance_options.num_threads = options_.num_threads;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (int i = 0; i < num_nodes(); ++i) pairs.emplace_back(poses_[i].data(), poses_[i].data());
    summary.covariance_ok = covariance.Compute(pairs, &problem);
    covariances_.assign(num_nodes(), Eigen::Matrix3d::Zero());
    if (summary.covariance_ok) {
      for (int i = 0; i < num_nodes(); ++i) {
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m;
        covariance.GetCovarianceBlock(poses_[i].data(), poses_[i].data(), m.data());
        covariances_[i] = m;
      }
    }
  }

  joint_covariances_.clear();
  if (!joint_pairs_.empty()) {
    ceres::Covariance::Options covariance_options;
    covariance_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    covariance_options.algorithm_type = ceres::SPARSE_QR;
    covariance_options.num_threads = options_.num_threads;
    ceres::Covariance covariance(covariance_options);
    // Each block pair once (Ceres refuses (x, y) next to (y, x)), fixed nodes left out.
    std::set<std::pair<int, int>> blocks;
    for (const auto& [a, b] : joint_pairs_) {
      for (int i : {a, b}) {
        if (!fixed_[i]) blocks.insert({i, i});
      }
      if (!fixed_[a] && !fixed_[b]) blocks.insert({std::min(a, b), std::max(a, b)});
    }
    std::vector<std::pair<const double*, const double*>> pairs;
    for (const auto& [a, b] : blocks) pairs.emplace_back(poses_[a].data(), poses_[b].data());
    if (covariance.Compute(pairs, &problem)) {
      const auto block = [&](int a, int b) {
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m = Eigen::Matrix3d::Zero();
        if (!fixed_[a] && !fixed_[b]) {
          if (a <= b) {
            covariance.GetCovarianceBlock(poses_[a].data(), poses_[b].data(), m.data());
          } else {
            covariance.GetCovarianceBlock(poses_[b].data(), poses_[a].data(), m.data());
            m.transposeInPlace();
          }
        }
        return Eigen::Matrix3d(m);
      };
      for (const auto& [a, b] : joint_pairs_) {
        Eigen::Matrix<double, 6, 6> joint;
        joint.topLeftCorner<3, 3>() = block(a, a);
        joint.bottomRightCorner<3, 3>() = block(b, b);
        joint.topRightCorner<3, 3>() = block(a, b);
        joint.bottomLeftCorner<3, 3>() = joint.topRightCorner<3, 3>().transpose();
        joint_covariances_.push_back(joint);
      }
    }
  }

  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

void PoseGraph::RequestJointCovariances(std::vector<std::pair<int, int>> pairs) {
  for (const auto& [a, b] : pairs) {
    if (a < 0 || b < 0 || a >= num_nodes() || b >= num_nodes() || a == b) {
      throw std::invalid_argument("PoseGraph::RequestJointCovariances: bad node pair (" +
                                  std::to_string(a) + ", " + std::to_string(b) + ")");
    }
  }
  joint_pairs_ = std::move(pairs);
}

}  // namespace wheelslam::backend
