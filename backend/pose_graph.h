// An SE(2) pose graph solved with Ceres (SPARSE_NORMAL_CHOLESKY, Eigen's LDL^T): nodes hold
// T_world_node, constraints are relative poses with an information matrix (odometry and loop
// closures, common::RelativePoseConstraint). The first node is held fixed (gauge freedom). Loop
// constraints get a robust loss (DCS by default) and, optionally, outlier rejection: after the
// robust solve every loop whose Mahalanobis distance still exceeds a chi-square gate is dropped
// and the graph re-solved, until no loop is dropped.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "backend/robust_loss.h"
#include "common/loop_closure.h"
#include "common/pose2.h"

namespace wheelslam::backend {

/// Robust treatment of loop constraints and solver limits. The config keys named in Validate()
/// are those of pipeline/backend_config.cc (backend.robust.*, backend.solver.*).
struct PoseGraphOptions {
  /// Loss on loop constraints: none | huber | cauchy | dcs. Odometry never gets a loss.
  LossKind loop_loss = LossKind::kDcs;
  /// Huber/Cauchy: scale a on the whitened residual norm (> 0); DCS: Phi on the squared
  /// whitened residual (> 0). 7.81, the 95 % chi-square quantile for 3 degrees of freedom,
  /// keeps loops that agree with the graph at full weight when their information is honest
  /// (DCS's authors use 1 on graphs whose information is conservative; with calibrated
  /// information 1 down-weights true loops, docs/experiments/backend-robust-schedule.md).
  double loop_loss_scale = 7.81;
  /// Graduated non-convexity (after Yang et al., RA-L 2020) for the dcs and cauchy losses: solve
  /// first with the loss's scale widened by mu until the `gnc_quantile` quantile of the loops'
  /// initial r^T r is in its quadratic zone (mu = that quantile / scale), then shrink mu by
  /// `gnc_factor` per stage down to 1, each stage warm-started from the last (and no wider
  /// than that quantile at the last stage's solution says). Without it a
  /// bounded loss trusts the initial guess: true loops far from it (large drift) are switched
  /// off from the start. With a quantile rather than the maximum, far-off false loops (a
  /// minority) do not widen the loss for everyone.
  bool graduated = true;
  /// Quantile of the initial loop r^T r that sets mu (0 < q <= 1; 1 = the maximum).
  double gnc_quantile = 0.5;
  /// mu's divisor per stage (> 1).
  double gnc_factor = 4.0;
  /// Iteration cap of each intermediate stage (>= 1); the last stage uses max_iterations.
  int gnc_stage_iterations = 5;
  /// Drop loops whose squared Mahalanobis distance stays above `rejection_chi2` after the solve
  /// (and take back loops added as rejected that come within it).
  bool reject_outliers = true;
  /// Gate on r^T r for 3 degrees of freedom (> 0); 16.27 is the 99.9 % chi-square quantile.
  double rejection_chi2 = 16.27;
  /// At most this many solve-and-reject rounds per Solve() (>= 1).
  int max_rejection_rounds = 4;
  /// Levenberg-Marquardt iterations per round (>= 1).
  int max_iterations = 100;
  /// Ceres convergence tolerances (> 0): relative cost decrease, gradient, step. The minimum of
  /// a long drive's graph can be flat along a weakly observed direction (the heading-bias and
  /// scale states, a tail after the last loop): at 1e-10 / 1e-8 a solve stopped 1.1 m from it
  /// where the cost still differed by 6.5e-7 of itself (`car_route` seed 3,
  /// docs/experiments/backend-batch-check.md).
  double function_tolerance = 1e-11;
  /// The relative cost-decrease tolerance of a rejection round that changes the loop set (> 0):
  /// its solution only decides the next round's set, so only the last round, after which no
  /// loop changes, converges to function_tolerance (when that is tighter). A batch solve and a
  /// warm-started one of the same final set then meet at the same minimum, which a loose
  /// tolerance left up to 10 cm apart on a 12 km drive (docs/experiments/backend-batch-check.md).
  double intermediate_function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  /// Threads for Jacobian evaluation (>= 1).
  int num_threads = 1;
  /// Also compute each node's marginal covariance (ceres::Covariance) after the solve.
  bool compute_covariance = false;

  /// Throws common::ConfigError naming the key (backend.robust.* / backend.solver.*).
  void Validate() const;
};

struct PoseGraphSummary {
  int iterations = 0;          ///< LM iterations, all rounds
  int rounds = 0;              ///< solve-and-reject rounds
  int stages = 0;              ///< graduated stages (1 without graduation)
  double seconds = 0.0;        ///< wall time of Solve(), including problem construction
  double initial_cost = 0.0;   ///< Ceres cost (1/2 sum rho(r^T r)) of the initial guess
  double final_cost = 0.0;     ///< after the last round (rejected loops excluded)
  bool converged = false;      ///< Ceres reported convergence in the last round
  bool covariance_ok = false;  ///< covariances were requested and computed
  int num_rejected = 0;        ///< loops left out of the solution
  std::string message;         ///< Ceres's termination message of the last round
};

/// The state of one constraint after Solve().
struct ConstraintResult {
  double chi2 = 0.0;    ///< r^T r = e^T I e at the solution
  double weight = 1.0;  ///< the robust loss's weight rho'(chi2) (1 for odometry); 0 if rejected
  bool rejected = false;
};

class PoseGraph {
 public:
  explicit PoseGraph(const PoseGraphOptions& options);

  /// Adds a node with its initial guess (the warm start); returns its index (0, 1, ...).
  int AddNode(const common::Pose2& initial_guess);
  /// Node 0 is fixed by default; any node can be fixed or freed.
  void SetFixed(int node, bool fixed);
  bool IsFixed(int node) const { return fixed_.at(node); }
  /// Throws common::DataError for unknown nodes, from == to, or an information matrix that is
  /// not symmetric positive definite. Returns the constraint's index. A loop added as
  /// `rejected` (e.g. rejected by an earlier solve of the same loop) starts outside the graph
  /// and is taken back in when the solution agrees with it (r^T r within the gate).
  ///
  /// `multiplicity` n > 1 marks a loop that fuses n agreeing loops between the same two nodes
  /// (information summed, measurement information-weighted): the robust treatment then acts as
  /// it would on n members that each carry 1/n of its r^T r, i.e. loss n rho(s / n) (DCS Phi
  /// and the Huber/Cauchy a^2 times n), the gate at n times rejection_chi2, and the graduation
  /// on s / n. Without it a run of closures fused into one factor would look n times as
  /// inconsistent as each of its members.
  int AddConstraint(const common::RelativePoseConstraint& constraint, bool rejected = false,
                    int multiplicity = 1);

  /// Scalar states: one-dimensional parameter blocks that odometry measurements depend on
  /// linearly (Wheel-INS's correlated errors, a heading-rate bias or a distance scale, which
  /// independent per-row noise cannot represent). Returns the state's index (0, 1, ...).
  int AddScalar(double initial_value);
  /// Constraint k's measurement becomes z + jacobian x_s (accumulating over calls; odometry
  /// only: a loop's measurement does not depend on the odometry's errors).
  void CoupleScalar(int constraint, int scalar, const Eigen::Vector3d& jacobian);
  /// A Gaussian factor (x_b - phi x_a) / std on two scalar states (a Gauss-Markov step), or with
  /// a < 0 a zero-mean prior x_b / std. Throws common::DataError for unknown states or std <= 0.
  /// With `mean` >= 0 the step is about that state: ((x_b - x_m) - phi (x_a - x_m)) / std, and
  /// a < 0 a prior of x_b about x_m.
  void AddScalarFactor(int a, int b, double phi, double std, int mean = -1);
  /// A considered state (Schmidt's "consider" parameter) stays at its value in the solve but
  /// counts in the covariances: for a state the constraints can barely observe (a distance
  /// scale, which a graph of relative poses only sees through its prior), estimating it moves
  /// the solution by what the noise says, while ignoring it makes the covariance optimistic.
  void SetScalarConsidered(int scalar, bool considered);
  int num_scalars() const { return static_cast<int>(scalars_.size()); }
  const std::vector<double>& scalars() const { return scalars_; }
  /// Constraint k's measurement with its scalar couplings at the current values.
  common::Pose2 EffectiveMeasurement(int k) const;
  /// Replaces the free nodes' guesses by the graph's linear approximation (headings, then
  /// positions: LinearInitialization, linear_initialization.h) over every constraint not
  /// added as rejected, measurements at the current scalar states. For a batch solve from a
  /// drifted dead reckoning.
  void InitializeLinear();

  /// Solves from the current node values and leaves the solution in them.
  PoseGraphSummary Solve();

  int num_nodes() const { return static_cast<int>(poses_.size()); }
  int num_constraints() const { return static_cast<int>(constraints_.size()); }
  common::Pose2 pose(int node) const;
  std::vector<common::Pose2> poses() const;
  const common::RelativePoseConstraint& constraint(int index) const { return constraints_[index]; }
  const std::vector<ConstraintResult>& results() const { return results_; }
  /// Marginal covariance of node i (order north, east, heading) from the last Solve() with
  /// compute_covariance; zero for fixed nodes.
  const std::vector<Eigen::Matrix3d>& covariances() const { return covariances_; }
  const PoseGraphOptions& options() const { return options_; }

  /// Node pairs (a, b), a != b, whose joint covariance the next Solve() computes (order: node
  /// a's north, east, heading, then node b's); an empty list computes none.
  void RequestJointCovariances(std::vector<std::pair<int, int>> pairs);
  /// One 6x6 covariance per requested pair after Solve() (zero blocks for fixed nodes); empty
  /// when none were requested or Ceres could not compute them.
  const std::vector<Eigen::Matrix<double, 6, 6>>& joint_covariances() const {
    return joint_covariances_;
  }

 private:
  PoseGraphOptions options_;
  std::vector<std::array<double, 3>> poses_;  // (north, east, heading): one block per node
  std::vector<bool> fixed_;
  std::vector<common::RelativePoseConstraint> constraints_;
  std::vector<Eigen::Matrix3d> sqrt_information_;
  std::vector<ConstraintResult> results_;
  std::vector<bool> initially_rejected_;
  std::vector<int> multiplicity_;
  std::vector<Eigen::Matrix3d> covariances_;
  struct Coupling {
    int scalar;
    Eigen::Vector3d jacobian;
  };
  struct ScalarFactor {
    int a, b;
    double phi, std;
    int mean;  // -1: zero mean
  };
  std::vector<double> scalars_;
  std::vector<bool> considered_;
  std::vector<std::vector<Coupling>> couplings_;  // per constraint
  std::vector<ScalarFactor> scalar_factors_;
  /// e of constraint k at the current values (its couplings applied).
  Eigen::Vector3d Error(int k) const;
  std::vector<std::pair<int, int>> joint_pairs_;
  std::vector<Eigen::Matrix<double, 6, 6>> joint_covariances_;

  // The steps of Solve() (pose_graph.cc) on one Ceres problem.
  struct SolveProblem;
  /// r^T r of constraint k at the current values.
  double Chi2(int k) const;
  /// Adds every node and scalar state, the scalar factors and each constraint not rejected
  /// before this Solve() (resetting results_).
  void BuildProblem(SolveProblem* p);
  /// Constraint k's residual block (robust for loops).
  void AddResidual(SolveProblem* p, int k);
  /// mu of the first graduated stage (and the most a later one takes): the gnc_quantile
  /// quantile of the loops' r^T r / n at the current values over the loss's scale on the
  /// r^T r axis, at least 1.
  double GraduationStart() const;
  /// The graduated stages, then the loss at its own scale; true when a stage was solved (then
  /// summary->initial_cost is the initial guess's cost under the final loss).
  bool SolveGraduatedStages(SolveProblem* p, PoseGraphSummary* summary);
  /// The solve-and-reject rounds; with `initial_cost_from_first_round` the first round's
  /// initial cost is the summary's.
  void SolveRejectionRounds(SolveProblem* p, bool initial_cost_from_first_round,
                            PoseGraphSummary* summary);
  /// One Ceres solve to `function_tolerance`, its figures into the summary.
  void SolveRound(SolveProblem* p, double function_tolerance, bool take_initial_cost,
                  PoseGraphSummary* summary);
  /// Rejects the loops beyond the gate, takes back those added as rejected within it; returns
  /// how many changed.
  int UpdateRejections(SolveProblem* p);
  /// Each constraint's r^T r and weight, and the number rejected.
  void StoreResults(PoseGraphSummary* summary);
  /// The marginal (compute_covariance) and joint (RequestJointCovariances) covariances.
  void ComputeCovariances(SolveProblem* p, PoseGraphSummary* summary);
  bool ComputeNodeCovariances(SolveProblem* p);
  void ComputeJointCovariances(SolveProblem* p);
};

}  // namespace wheelslam::backend
