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

namespace {

ceres::Problem::Options ProblemOptions() {
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  // Rejections are rare: linear-time removal beats maintaining a hash set on every solve.
  options.enable_fast_removal = false;
  // Every block is built here from validated input (AddConstraint); Ceres's per-block checks
  // (aliasing, sizes) cost a measurable share of a Smoother re-solve.
  options.disable_all_safety_checks = true;
  return options;
}

// Calibrations of the solver (docs/experiments/backend-solve-speed.md; city10000 and the
// 32-lap campus drive, CPU seconds on a shared 2-core machine):
// - the sparse Cholesky: SuiteSparse's CHOLMOD, the back-end's design. Eigen's simplicial
//   LDL^T took half the time per iteration on a loaded 2-core machine (city10000: 49 iterations
//   in 2.2 s against 4.4 s CPU; CHOLMOD's supernodal factorization with its BLAS and OpenMP
//   threads spent the difference in futexes), not kept: measured on a busy machine only, and
//   the trust region and graduation below took the iterations down 4x with either library;
//   a dense solver for the re-solves' 20-60 nodes took 2-4x longer than the sparse one;
constexpr ceres::SparseLinearAlgebraLibraryType kSparseLibrary = ceres::SUITE_SPARSE;
// - the first trust region of a solve-and-reject round (Ceres's default is 1e4): a round
//   starts near its minimum (a graduated stage's solution, the last round's or solve's, or the
//   linear approximation), where Levenberg-Marquardt with the default region took many short
//   steps: city10000's two rounds 21 iterations against 6; the 32-lap drive's final stages 103
//   against 72, its batch check from the linear approximation 28 iterations to the output's
//   cost, 6 re-solves stopped at their iteration cap against 75. A step that does not pay
//   shrinks the region as before. The graduated stages, which start from the odometry, keep
//   the default.
constexpr double kRoundTrustRegionRadius = 1e8;

ceres::Solver::Options SolverOptions(const PoseGraphOptions& o) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.sparse_linear_algebra_library_type = kSparseLibrary;
  options.max_num_iterations = o.max_iterations;
  options.function_tolerance = o.function_tolerance;
  options.gradient_tolerance = o.gradient_tolerance;
  options.parameter_tolerance = o.parameter_tolerance;
  options.num_threads = o.num_threads;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  return options;
}

// Ceres's covariance of the parameter block pairs `pairs` of `problem` (SPARSE_QR on
// SuiteSparse); nullptr when Ceres cannot compute it (a rank-deficient problem).
std::unique_ptr<ceres::Covariance> ComputeCovariance(
    const std::vector<std::pair<const double*, const double*>>& pairs, ceres::Problem* problem,
    int num_threads) {
  ceres::Covariance::Options options;
  options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  options.algorithm_type = ceres::SPARSE_QR;
  options.num_threads = num_threads;
  auto covariance = std::make_unique<ceres::Covariance>(options);
  if (!covariance->Compute(pairs, problem)) return nullptr;
  return covariance;
}

// The scale parameter of the loop loss for r^T r widened by `factor`: Phi * factor for DCS,
// a * sqrt(factor) for Huber and Cauchy (whose a^2 is the scale on r^T r).
double LossScale(const PoseGraphOptions& o, double factor) {
  return o.loop_loss == LossKind::kDcs ? o.loop_loss_scale * factor
                                       : o.loop_loss_scale * std::sqrt(factor);
}

}  // namespace

// The Ceres problem of one Solve(), over poses_ and scalars_. One loss per loop multiplicity n
// (the scale of n fused loops is n times larger on the r^T r axis); wrappers let the graduated
// stages change the scale between solves. blocks[k] is constraint k's residual block, nullptr
// while the constraint is rejected.
struct PoseGraph::SolveProblem {
  explicit SolveProblem(const PoseGraphOptions& o) : options(o), solver_options(SolverOptions(o)) {}

  // The loss of loops of multiplicity n (made at the scale of the loss's own: mu = 1).
  ceres::LossFunction* LossOf(int n) {
    std::unique_ptr<ceres::LossFunctionWrapper>& loss = losses[n];
    if (!loss) {
      loss = std::make_unique<ceres::LossFunctionWrapper>(
          MakeLoss(options.loop_loss, LossScale(options, n)).release(), ceres::TAKE_OWNERSHIP);
    }
    return loss.get();
  }
  // Every loss widened by mu on the r^T r axis.
  void SetLossScale(double mu) {
    for (auto& [n, loss] : losses) {
      loss->Reset(MakeLoss(options.loop_loss, LossScale(options, mu * n)).release(),
                  ceres::TAKE_OWNERSHIP);
    }
  }

  const PoseGraphOptions& options;
  Pose2Manifold pose_manifold;
  std::map<int, std::unique_ptr<ceres::LossFunctionWrapper>> losses;
  ceres::Problem problem{ProblemOptions()};
  ceres::Solver::Options solver_options;
  std::vector<ceres::ResidualBlockId> blocks;
};

PoseGraphSummary PoseGraph::Solve() {
  const auto start = std::chrono::steady_clock::now();
  PoseGraphSummary summary;
  // 1. The problem: every node and scalar state, the scalar factors, the constraints not
  //    rejected before this Solve().
  SolveProblem p(options_);
  BuildProblem(&p);
  // 2. The graduated robust schedule: the loop loss widened, then shrunk to its own scale.
  const bool staged = SolveGraduatedStages(&p, &summary);
  // 3. Solve-and-reject rounds, the last converged to function_tolerance.
  SolveRejectionRounds(&p, /*initial_cost_from_first_round=*/!staged, &summary);
  // 4. Each constraint's r^T r and robust weight at the solution.
  StoreResults(&summary);
  // 5. The covariances requested.
  ComputeCovariances(&p, &summary);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

double PoseGraph::Chi2(int k) const { return (sqrt_information_[k] * Error(k)).squaredNorm(); }

void PoseGraph::BuildProblem(SolveProblem* p) {
  ceres::Problem& problem = p->problem;
  for (int i = 0; i < num_nodes(); ++i) {
    problem.AddParameterBlock(poses_[i].data(), 3, &p->pose_manifold);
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
  p->blocks.assign(num_constraints(), nullptr);
  for (int k = 0; k < num_constraints(); ++k) {
    results_[k] = ConstraintResult();
    results_[k].rejected = options_.reject_outliers && initially_rejected_[k];
    if (!results_[k].rejected) AddResidual(p, k);
  }
}

void PoseGraph::AddResidual(SolveProblem* p, int k) {
  const common::RelativePoseConstraint& c = constraints_[k];
  if (!couplings_[k].empty()) {
    // Odometry (never robust) whose measurement moves with scalar states.
    std::vector<Eigen::Vector3d> jacobians;
    std::vector<double*> blocks_of{poses_[c.from].data(), poses_[c.to].data()};
    for (const Coupling& coupling : couplings_[k]) {
      jacobians.push_back(coupling.jacobian);
      blocks_of.push_back(&scalars_[coupling.scalar]);
    }
    p->blocks[k] = p->problem.AddResidualBlock(
        new CoupledRelativePoseCost(c.measurement, sqrt_information_[k], std::move(jacobians)),
        nullptr, blocks_of);
    return;
  }
  const bool robust = c.is_loop && options_.loop_loss != LossKind::kNone;
  p->blocks[k] = p->problem.AddResidualBlock(
      new RelativePoseCost(c.measurement, sqrt_information_[k]),
      robust ? p->LossOf(multiplicity_[k]) : nullptr, poses_[c.from].data(), poses_[c.to].data());
}

double PoseGraph::GraduationStart() const {
  // The scale enters the loss as Phi (dcs) or a^2 (cauchy), so both widen by mu on the r^T r
  // axis.
  const double scale2 = options_.loop_loss == LossKind::kDcs
                            ? options_.loop_loss_scale
                            : options_.loop_loss_scale * options_.loop_loss_scale;
  std::vector<double> chi2;
  for (int k = 0; k < num_constraints(); ++k) {
    if (constraints_[k].is_loop && !results_[k].rejected) chi2.push_back(Chi2(k) / multiplicity_[k]);
  }
  if (chi2.empty()) return 1.0;
  const size_t q = std::min(
      chi2.size() - 1, static_cast<size_t>(std::ceil(options_.gnc_quantile * chi2.size())) - 1);
  std::nth_element(chi2.begin(), chi2.begin() + q, chi2.end());
  return std::max(1.0, chi2[q] / scale2);
}

bool PoseGraph::SolveGraduatedStages(SolveProblem* p, PoseGraphSummary* summary) {
  // Stages at scale * mu with mu from (quantile of the initial loop chi2) / scale down to 1.
  const bool graduated = options_.graduated && (options_.loop_loss == LossKind::kDcs ||
                                                options_.loop_loss == LossKind::kCauchy);
  double mu = graduated ? GraduationStart() : 1.0;
  const bool staged = mu > 1.0;
  if (staged) {
    // The cost of the initial guess under the final loss, before the stages move it.
    double cost = 0.0;
    p->problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    summary->initial_cost = cost;
  }
  while (mu > 1.0) {
    p->SetLossScale(mu);
    ceres::Solver::Options stage_options = p->solver_options;
    stage_options.max_num_iterations = options_.gnc_stage_iterations;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(stage_options, &p->problem, &ceres_summary);
    summary->iterations += ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
    ++summary->stages;
    // The next stage's mu: the schedule's step, or less when this stage already brought the
    // loops' quantile within a narrower loss (read as at the start): once the loops agree with
    // the graph, more widened stages only repeat its minimum (city10000 from the odometry: the
    // first stage reached cost 256.41 of the final 255.99; five more stages of five iterations
    // each moved it by 0.33).
    mu = std::min(mu / options_.gnc_factor, GraduationStart());
  }
  if (graduated) p->SetLossScale(1.0);
  ++summary->stages;
  return staged;
}

void PoseGraph::SolveRejectionRounds(SolveProblem* p, bool initial_cost_from_first_round,
                                     PoseGraphSummary* summary) {
  // A round that changes the loop set only decides the next round's set: it converges to
  // intermediate_function_tolerance, and the solution of the final set to function_tolerance
  // (its set checked once more while rounds are left). When the rounds run out with the set
  // still changing, one more solve without a check: the output is always the minimum of the
  // loops it reports as in.
  const int rounds = options_.reject_outliers ? options_.max_rejection_rounds : 1;
  const double tight = options_.function_tolerance;
  const double coarse = std::max(tight, options_.intermediate_function_tolerance);
  bool tight_next = !options_.reject_outliers || coarse == tight;
  for (int round = 0; round < rounds; ++round) {
    const bool was_tight = tight_next;
    SolveRound(p, tight_next ? tight : coarse, round == 0 && initial_cost_from_first_round,
               summary);
    summary->rounds = round + 1;
    if (!options_.reject_outliers) return;
    const int changes = UpdateRejections(p);
    if (changes == 0 && was_tight) return;  // the last solve was tight and left the set as it was
    // With the set changed the next round may stop early (unless both tolerances are one).
    tight_next = changes == 0 || coarse == tight;
  }
  SolveRound(p, tight, /*take_initial_cost=*/false, summary);
}

void PoseGraph::SolveRound(SolveProblem* p, double function_tolerance, bool take_initial_cost,
                           PoseGraphSummary* summary) {
  ceres::Solver::Options round_options = p->solver_options;
  round_options.function_tolerance = function_tolerance;
  round_options.initial_trust_region_radius = kRoundTrustRegionRadius;
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(round_options, &p->problem, &ceres_summary);
  if (take_initial_cost) summary->initial_cost = ceres_summary.initial_cost;
  summary->final_cost = ceres_summary.final_cost;
  summary->iterations += ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  summary->converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  summary->message = ceres_summary.message;
}

int PoseGraph::UpdateRejections(SolveProblem* p) {
  // Reject what disagrees; take back loops rejected before this Solve() that now agree (a loop
  // rejected in this Solve() stays out, so the rounds cannot oscillate).
  int changes = 0;
  for (int k = 0; k < num_constraints(); ++k) {
    if (!constraints_[k].is_loop) continue;
    const double chi2 = Chi2(k);
    const double gate = options_.rejection_chi2 * multiplicity_[k];
    if (!results_[k].rejected && chi2 > gate) {
      results_[k].rejected = true;
      p->problem.RemoveResidualBlock(p->blocks[k]);
      p->blocks[k] = nullptr;
      ++changes;
    } else if (results_[k].rejected && initially_rejected_[k] && chi2 <= gate) {
      results_[k].rejected = false;
      initially_rejected_[k] = false;
      AddResidual(p, k);
      ++changes;
    }
  }
  return changes;
}

void PoseGraph::StoreResults(PoseGraphSummary* summary) {
  for (int k = 0; k < num_constraints(); ++k) {
    ConstraintResult& r = results_[k];
    summary->num_rejected += r.rejected ? 1 : 0;
    r.chi2 = Chi2(k);
    r.weight = r.rejected ? 0.0
               : constraints_[k].is_loop
                   ? LossWeight(options_.loop_loss, LossScale(options_, multiplicity_[k]), r.chi2)
                   : 1.0;
  }
}

void PoseGraph::ComputeCovariances(SolveProblem* p, PoseGraphSummary* summary) {
  // Considered states count in the covariances (their blocks free, with their priors).
  if (options_.compute_covariance || !joint_pairs_.empty()) {
    for (size_t k = 0; k < scalars_.size(); ++k) {
      if (considered_[k]) p->problem.SetParameterBlockVariable(&scalars_[k]);
    }
  }
  covariances_.clear();
  if (options_.compute_covariance) summary->covariance_ok = ComputeNodeCovariances(p);
  joint_covariances_.clear();
  if (!joint_pairs_.empty()) ComputeJointCovariances(p);
}

bool PoseGraph::ComputeNodeCovariances(SolveProblem* p) {
  std::vector<std::pair<const double*, const double*>> pairs;
  for (int i = 0; i < num_nodes(); ++i) pairs.emplace_back(poses_[i].data(), poses_[i].data());
  const std::unique_ptr<ceres::Covariance> covariance =
      ComputeCovariance(pairs, &p->problem, options_.num_threads);
  covariances_.assign(num_nodes(), Eigen::Matrix3d::Zero());
  if (covariance == nullptr) return false;
  for (int i = 0; i < num_nodes(); ++i) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m;
    covariance->GetCovarianceBlock(poses_[i].data(), poses_[i].data(), m.data());
    covariances_[i] = m;
  }
  return true;
}

void PoseGraph::ComputeJointCovariances(SolveProblem* p) {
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
  const std::unique_ptr<ceres::Covariance> covariance =
      ComputeCovariance(pairs, &p->problem, options_.num_threads);
  if (covariance == nullptr) return;
  const auto block = [&](int a, int b) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> m = Eigen::Matrix3d::Zero();
    if (!fixed_[a] && !fixed_[b]) {
      if (a <= b) {
        covariance->GetCovarianceBlock(poses_[a].data(), poses_[b].data(), m.data());
      } else {
        covariance->GetCovarianceBlock(poses_[b].data(), poses_[a].data(), m.data());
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
