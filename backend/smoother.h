// The run-time back-end: smooths the whole trajectory with a pose graph each time the best
// particle's lineage gains (or changes) loop closures, warm-started from the previous solution.
//
// Graph: keyframe nodes at rows 0, K, 2K, ... plus the newest row (K = keyframe_spacing_rows
// in the re-solves, final_keyframe_spacing_rows in the final solve); odometry factors between
// consecutive nodes from the DR increments (backend/odometry.h); loop constraints from each
// closure (backend/loop_constraints.h), each endpoint moved to its nearest node by composing
// the odometry between them (its covariance added), and the constraints between the same two
// nodes fused into one factor (information summed; robust treatment per constraint). The rows
// between nodes are recovered along the odometry: the forward prediction from the node before
// and the backward prediction from the node after, blended by travelled distance, so the
// smoothed trajectory is continuous and equals DR's shape between nodes.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

#include "backend/constraint_unit.h"
#include "backend/g2o_io.h"
#include "backend/graph_stage.h"
#include "backend/loop_constraints.h"
#include "backend/odometry.h"
#include "backend/odometry_calibration.h"
#include "backend/pose_graph.h"
#include "backend/revisit_model.h"
#include "backend/solve_window.h"
#include "common/angles.h"
#include "common/dr_types.h"
#include "common/loop_closure.h"
#include "common/pose2.h"

namespace wheelslam::backend {

/// How loop closures become graph constraints (BackendOptions::constraint_model).
enum class ConstraintModel { kRevisit, kClosure };

/// Options of the back-end: the config keys backend.* (pipeline/backend_config.cc), and a few
/// members that are not keys (said so in their docs): calibrations that the tests vary.
struct BackendOptions {
  /// backend.enabled: run the back-end at all.
  bool enabled = true;
  /// backend.keyframe_spacing_rows: rows between graph nodes in the re-solves during the run
  /// (>= 1; 1 = a node per row).
  int keyframe_spacing_rows = 80;
  /// backend.final_keyframe_spacing_rows: rows between graph nodes in the final solve (>= 1),
  /// warm-started from the last re-solve: the re-solves during the run stay cheap, the
  /// trajectory written at the end has the finer resolution.
  int final_keyframe_spacing_rows = 20;
  /// backend.odometry.heading_drift_std_deg_per_100m, distance_scale_std: Wheel-INS's
  /// correlated errors as states of the graph (0 = that state off). Per-row noise is
  /// independent from row to row, while a residual gyro bias turns every row of hundreds of
  /// metres the same way and a wheel-radius error scales every distance: the odometry factor
  /// between two nodes reads its heading increments as dphi - c d and its distances as
  /// d (1 - s) (backend/odometry.h, ChainBiasJacobians), with
  /// - c, a constant heading-rate bias per run, zero-mean prior std `heading_drift_std`
  ///   [rad per metre travelled; the key: deg per 100 m];
  /// - s, a distance scale error per run (measured / true - 1), prior std `distance_scale_std`,
  ///   only counted in the final solve's covariances, not estimated (a consider parameter:
  ///   PoseGraph::SetScalarConsidered): loop closures say "the same place", which a uniformly
  ///   scaled trajectory satisfies as well, so they hardly observe s.
  double heading_drift_std_rad_per_m = common::DegToRad(0.15) / 100.0;
  double distance_scale_std = 0.005;
  /// backend.odometry.heading_noise_from_revisits: the final solve scales the odometry's heading
  /// variances (per row and the bias prior) by the variance factor the run's revisits measure,
  /// tightening only (backend/odometry_calibration.h); false keeps the configured noise.
  bool heading_noise_from_revisits = true;
  /// backend.odometry.distance_std_ratio / heading_increment_std_deg: the odometry's own noise
  /// (sigma_d = ratio * d per row; sigma_h per row). Negative (the keys' `frontend`): the
  /// front-end's motion noise, frontend.motion.* (the constructor's arguments).
  double distance_std_ratio = -1.0;
  double heading_increment_std_rad = -1.0;
  /// How closures become constraints: kRevisit, the model of the program (closures grouped
  /// into revisits, one offset estimated per revisit from the roll and curvature profiles,
  /// information that does not grow with the closures; backend/revisit_model.h); kClosure,
  /// every closure its own constraint pairs (backend/loop_constraints.h), a simpler model the
  /// tests use to check the graph's bookkeeping. Not a config key.
  ConstraintModel constraint_model = ConstraintModel::kRevisit;
  /// backend.revisit.*: the revisit model.
  RevisitModelOptions revisit;
  /// The closure model's options (constraint_model kClosure only).
  ConstraintModelOptions constraint;
  /// backend.robust.* and backend.solver.*: loss, rejection and limits (for the final solve).
  PoseGraphOptions graph;
  /// backend.incremental.window_nodes: once the graph of a re-solve during the run would hold
  /// more than `full_solve_nodes` keyframe nodes, the re-solve frees only the newest this many
  /// keyframe nodes and the newest row; the node before them and the older nodes that loop
  /// constraints of the window reach are held at the last solution (>= 0; 0: every re-solve
  /// frees the whole history, as before). Finish() always solves all rows.
  int incremental_window_nodes = 20;
  /// Not a key (a calibration, docs/experiments/backend-incremental.md): re-solves over at most
  /// this many keyframe nodes free them all (>= 1), so the first laps (a first closure after a
  /// long loop bends all of it) are solved whole.
  int incremental_full_solve_nodes = 120;
  /// Not a key (the same): a re-solve frees all nodes again once the history has grown by this
  /// fraction since the last such re-solve (> 0): old history relaxes now and then, at a cost
  /// that stays proportional to the drive over the run (a geometric series of full solves: O(1)
  /// amortised per row).
  double incremental_full_solve_growth = 0.25;
  /// backend.check_final_batch: after the final solve, solve its final constraint set once
  /// more from scratch and report the largest distance between the two solutions
  /// (FinalGraph::batch_check_max_m; summary.json backend.batch_check_max_m). Costs a second
  /// final solve; the output is unchanged.
  bool check_final_batch = false;
  /// Not a key (the tests compare it with separate factors): fuse the loop constraints between
  /// the same two nodes into one factor (exact for least squares; the robust treatment still
  /// acts per constraint, see PoseGraph::AddConstraint), so a re-solve's cost follows node
  /// pairs, not closures.
  bool fuse_loops = true;
  /// backend.solve_every_update: re-solve after every row that changes the closure set; false
  /// solves only at Finish().
  bool solve_every_update = true;
  /// backend.compute_covariance: per-pose marginal covariance after the final solve
  /// (graph.compute_covariance is ignored; this flag decides).
  bool compute_covariance = false;

  /// Throws common::ConfigError naming the backend.* key, the value and the constraint.
  void Validate() const;
};

struct SolveReport {
  int row = 0;  ///< the newest row in the graph
  int iterations = 0;
  double seconds = 0.0;  ///< wall time of the whole re-solve (graph construction included)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_nodes = 0;       ///< nodes in the graph (free and held)
  int num_free_nodes = 0;  ///< nodes the solve could move (the others held constant)
  int num_loops = 0;         ///< loop constraints in the graph (pairs of all closures)
  int num_loop_factors = 0;  ///< graph factors carrying them (fused per node pair)
  int num_rejected = 0;
  bool converged = false;
  bool final = false;  ///< the solve of Finish()
};

/// One loop constraint as used in the final solve.
struct LoopReport {
  common::LoopClosure closure;  ///< as the front-end accepted it (the revisit's sample row)
  int revisit = -1;             ///< index of its revisit (ClosureReport::revisit)
  common::Pose2 measurement;    ///< pose of to_row in the frame of from_row
  /// Stds of the measurement alone (along, cross, heading) and the number of constraints that
  /// share its revisit's along/cross error (the graph carries those with share x the variance).
  Eigen::Vector3d marginal_std = Eigen::Vector3d::Zero();
  int share = 1;
  /// The constraints that share its along error: its own revisit's (share), or for an
  /// unlocated revisit its pass pair's unlocated ones.
  int along_share = 1;
  int matched_row = 0;          ///< k' after the lag refinement
  double refined_correlation = 0.0;
  int from_row = 0;       ///< older row of this pair (k' - m)
  int to_row = 0;         ///< newer row of this pair (i - m)
  double residual = 0.0;  ///< whitened residual norm sqrt(r^T r) after the final solve
  double weight = 1.0;    ///< robust weight rho'(r^T r); 0 when rejected
  bool rejected = false;
  /// Lateral offset of the lane hypothesis the final solve chose for its revisit (0: the same
  /// lane as the matched pass; +-backend.revisit.lane_width_m), included in `measurement`.
  double lane_offset_m = 0.0;
};

/// One closure of the final lineage and what became of it.
struct ClosureReport {
  common::LoopClosure closure;
  int revisit = -1;              ///< the revisit it belongs to (0, 1, ... in row order)
  double matched_position = 0.0;  ///< row - D: the old pass's (fractional) row it matches
  double offset_std_m = 0.0;     ///< std of that match along the track
  bool located = false;          ///< the profiles located the offset (else the cell's)
  /// used | downweighted | rejected (by the graph's gate) | inconsistent (by the model)
  std::string status = "used";
  double weight = 1.0;           ///< mean robust weight of its revisit's constraints
  bool rejected = false;
};

/// One revisit of the final lineage (a unit of the final solve: the revisit model's revisit, the
/// closure model's closure) and what the final solve did with it (revisits.csv). The status is
/// its closures' in loops.csv (ClosureReport::status); the reason says why in a fixed phrase.
struct RevisitReport {
  int revisit = -1;  ///< ClosureReport::revisit, LoopReport::revisit
  /// Rows of the new pass's first and last closure, and the old pass's (fractional) rows they
  /// match (row - D).
  int first_row = 0, last_row = 0;
  double old_first_row = 0.0, old_last_row = 0.0;
  int num_closures = 0;
  /// D [rows] and the particle's own offset it started from (the closures' median i - k), the
  /// along std of D [m] and the mean row step [m]; `located`: the profiles located D (else the
  /// particle's offset with the fallback std).
  double offset_rows = 0.0, particle_offset_rows = 0.0;
  double offset_std_m = 0.0;
  double row_step_m = 0.0;
  bool located = false;
  bool pair_located = false;  ///< located about its pass pair's joint offset (pass_pairs.h)
  /// The profiles at D: roll correlation and curvature residual [rad/row]; `compared`: the
  /// profiles were long enough to compare (else both are 0 and unchecked).
  bool compared = false;
  double roll_correlation = 0.0;
  double curvature_rms_rad = 0.0;
  double lane_offset_m = 0.0;  ///< the lane hypothesis the final solve chose (0: its own lane)
  /// The model's constraints; of them in the final graph (a constraint whose ends share a node is
  /// left out), rejected by its gate and down-weighted (robust weight below 0.5) there.
  int num_constraints = 0;
  int num_in_graph = 0, num_rejected = 0, num_downweighted = 0;
  double weight = 0.0;        ///< mean robust weight of its constraints in the graph (rejected: 0)
  double max_residual = 0.0;  ///< largest whitened residual sqrt(r^T r) of them at the solution
  std::string status;         ///< used | downweighted | rejected | inconsistent | unused
  /// Why, the first that applies: inconsistent by the "roll correlation" or the "curvature
  /// residual" check; unused: "tight turn" (no calm row to place a constraint) or "not in graph"
  /// (each constraint's ends on one node); "chi2 gate" (all its constraints rejected);
  /// "partly rejected"; "robust loss" (all down-weighted); "partly down-weighted"; "other lane"
  /// (the lane stage took it a lane aside); "fallback std" (the profiles did not locate its
  /// offset); "agrees".
  std::string reason;
};

/// The graph of the final solve, for export (`wheelslam run --export-graph`): vertex i is graph
/// node i, at DR row node_rows[i], holding its solved pose (vertex 0 fixed); the odometry edges
/// between consecutive nodes, then the loop factors (constraints between the same two nodes
/// fused), each with the solve's result.
struct FinalGraph {
  std::vector<int> node_rows;
  G2oGraph graph;
  std::vector<ConstraintResult> results;  ///< one per edge
  /// The constant heading-rate bias state of the final solve [rad/m] (0 where off;
  /// BackendOptions::heading_drift_std_rad_per_m). The exported odometry edges already have it
  /// applied. (The distance scale error is only considered: it stays 0.)
  double heading_drift_rad_per_m = 0.0;
  /// The variance factor of the odometry's heading noise that the revisits measured before the
  /// final solve, and the factor the final solve applied (1: the configured noise;
  /// BackendOptions::heading_noise_from_revisits).
  VarianceFactor heading_noise_estimate;
  double heading_noise_factor = 1.0;
  /// With BackendOptions::check_final_batch: the largest horizontal distance between the output
  /// and the final constraint set solved again from scratch [m], and its row; -1 without.
  double batch_check_max_m = -1.0;
  int batch_check_row = -1;
  /// The cost (Ceres's 1/2 sum rho(r^T r), rejected loops out) of that problem at the output
  /// and at the solution from scratch: where the two solutions differ, which fits better.
  double batch_check_output_cost = -1.0;
  double batch_check_cost = -1.0;
};

/// Joint smoothing of a prior map's drives with the drive localized in it (Smoother::SetJointMap):
/// what the final solve needs beyond the held map to free the map's drives too.
struct JointMap {
  /// The map drives' own closures (each map run's final lineage: its loops.csv), in the
  /// smoother's rows, ordered by row; a closure's two rows may lie in two map drives.
  std::vector<common::LoopClosure> closures;
  /// Per map drive after the first: its start as its run was given it (input.initial_pose), a
  /// prior on its first node; a zero covariance holds the node there. The first map drive's first
  /// node is held at its map pose: the gauge, so the outputs stay in the map's frame.
  std::vector<UncertainPose2> starts;
};

/// What a run drives: a program gets its Smoother from the dynamically loaded solver module
/// (solver_module.h) and uses it through this interface alone, so that it links no Ceres symbol
/// (nor the Smoother's type information).
class SmootherInterface {
 public:
  virtual ~SmootherInterface() = default;
  /// Called after the front-end processed `row`, with ALL accepted closures in the lineage of
  /// the current best particle, ordered by row. If the set differs from the previous call (new
  /// closures or a lineage switch) the loop set is rebuilt and the graph over rows [0, row]
  /// re-solved, warm-started from the previous solution. Returns true if it solved.
  virtual bool Update(int row, const std::vector<common::LoopClosure>& best_lineage_closures) = 0;
  /// The same, with the caller's word that the first `unchanged_prefix` closures equal (row,
  /// matched_row) those of the previous call's list (e.g. frontend's UpdateLineageClosures):
  /// then the change detection and the revisit bookkeeping cost the changed suffix only, where
  /// the overload above compares the whole list.
  virtual bool Update(int row, const std::vector<common::LoopClosure>& best_lineage_closures,
                      size_t unchanged_prefix) = 0;
  /// The final solve over all num_rows rows; fills poses(), loops() and covariances().
  virtual void Finish(const std::vector<common::LoopClosure>& best_lineage_closures) = 0;
  /// One smoothed pose per processed row (valid after Finish()).
  virtual const std::vector<common::Pose2>& poses() const = 0;
  /// Each loop constraint as used in the final solve, ordered by closure row.
  virtual const std::vector<LoopReport>& loops() const = 0;
  /// Each closure of the final lineage with its revisit and fate (after Finish()).
  virtual const std::vector<ClosureReport>& closure_reports() const = 0;
  /// Each revisit of the final lineage and what the final solve did with it (after Finish()).
  virtual const std::vector<RevisitReport>& revisit_reports() const = 0;
  /// Every solve: re-solves during the run, then the final one.
  virtual const std::vector<SolveReport>& solves() const = 0;
  /// Per-row marginal covariance (north, east, heading) when compute_covariance (after Finish);
  /// rows between nodes take their nearer node's covariance plus the odometry's.
  virtual const std::vector<Eigen::Matrix3d>& covariances() const = 0;
  /// Appends the next DR row (streaming: the rows need not be known when the smoother is made;
  /// Update and Finish see the rows added so far). Grown row by row, the smoother gives the
  /// same bytes as one made with all rows at once: nothing looks past the newest closure's row.
  virtual void AddRow(const common::DrRow& row) = 0;
  /// Room for `rows` rows in total (optional).
  virtual void Reserve(int rows) = 0;
  /// The current estimate of a row's pose: the last solve's, carried along the odometry past
  /// its newest node (the dead reckoning before the first solve). Valid before Finish() too.
  virtual common::Pose2 Estimate(int row) const = 0;
  /// Rows the smoother holds.
  virtual int num_rows() const = 0;
  /// Localization in a prior map: rows [0, first_row) are earlier drives' (rows that belong to
  /// none may pad them; `map_starts`: each drive's first row, ascending, below first_row), held
  /// at `poses` in every solve (the map is the reference); loops reach
  /// each such row as a held node of its own, and no odometry joins them to the drive, whose row
  /// 0 is `first_row` (a multiple of both keyframe spacings). The drive starts at `start`: a
  /// prior on its first node where the covariance is not zero, else held there. Before the first
  /// Update; throws std::invalid_argument otherwise or for bad sizes.
  virtual void SetPriorMap(int first_row, std::vector<common::Pose2> poses,
                           const UncertainPose2& start, std::vector<int> map_starts) = 0;
  /// The drive's row 0 at `start` (its dead reckoning from there) instead of the origin with the
  /// initial heading; before the first Update (std::invalid_argument otherwise).
  virtual void SetStart(const common::Pose2& start) = 0;
  /// After SetPriorMap, before the first Update: the final solve frees the map's rows as well,
  /// one graph of every drive (each map drive's nodes joined by its own odometry and its own
  /// closures, `joint.closures`; no odometry between drives; a heading-rate bias state per
  /// drive), so that the drive's closures against the map correct the map too; poses() then
  /// holds the map drives' new poses in their rows. The re-solves during the run keep the map
  /// held, and the final solve has no lane stage (every revisit in its own lane). Throws
  /// std::invalid_argument for bad sizes or rows.
  virtual void SetJointMap(JointMap joint) = 0;
  /// The graph of the final solve (valid after Finish()).
  virtual const FinalGraph& final_graph() const = 0;
};

class Smoother final : public SmootherInterface {
 public:
  /// `rows`: the whole DR file; `num_rows`: how many the front-end processes (data_fraction);
  /// `initial_heading_rad` and the front-end's motion noise (distance std = ratio * d;
  /// heading-increment std [rad]) give the dead reckoning and the odometry covariance.
  /// Throws common::ConfigError for invalid options, std::invalid_argument for bad sizes.
  Smoother(const BackendOptions& options, const std::vector<common::DrRow>& rows, int num_rows,
           double initial_heading_rad, double distance_std_ratio, double heading_increment_std_rad);

  bool Update(int row, const std::vector<common::LoopClosure>& best_lineage_closures) override;
  bool Update(int row, const std::vector<common::LoopClosure>& best_lineage_closures,
              size_t unchanged_prefix) override;
  void Finish(const std::vector<common::LoopClosure>& best_lineage_closures) override;
  const std::vector<common::Pose2>& poses() const override { return poses_; }
  const std::vector<LoopReport>& loops() const override { return loops_; }
  const std::vector<ClosureReport>& closure_reports() const override { return closure_reports_; }
  const std::vector<RevisitReport>& revisit_reports() const override { return revisit_reports_; }
  const std::vector<SolveReport>& solves() const override { return solves_; }
  const std::vector<Eigen::Matrix3d>& covariances() const override { return covariances_; }
  void AddRow(const common::DrRow& row) override;
  void Reserve(int rows) override;
  common::Pose2 Estimate(int row) const override;
  /// The last solve's constant heading-rate bias [rad/m] (0 where off).
  double heading_drift_rad_per_m() const { return solved_drift_; }
  /// The dead reckoning the graph starts from (one pose per processed row).
  const std::vector<common::Pose2>& dead_reckoning() const { return dr_; }
  int num_rows() const override { return num_rows_; }
  const FinalGraph& final_graph() const override { return final_graph_; }
  void SetPriorMap(int first_row, std::vector<common::Pose2> poses, const UncertainPose2& start,
                   std::vector<int> map_starts) override;
  void SetStart(const common::Pose2& start) override;
  void SetJointMap(JointMap joint) override;

 private:
  /// (first row, first matched row, last row, closure count, hash of all members' rows and
  /// matched rows): sibling lineages' spans may share the first four.
  using RevisitKey = std::tuple<int, int, int, int, uint64_t>;
  static RevisitKey KeyOf(const std::vector<common::LoopClosure>& closures,
                          const RevisitSpan& span);
  using ClosureKey = std::pair<int, int>;  // (row, matched_row)
  bool RevisitModel() const { return options_.constraint_model == ConstraintModel::kRevisit; }

  ConstraintUnit& Constraints(const common::LoopClosure& closure);
  /// The span's estimate (cached).
  ConstraintUnit& RevisitConstraints(const std::vector<common::LoopClosure>& closures,
                                    RevisitSpan span);
  /// The odometry factors between consecutive nodes (node indices 0, 1, ... of node_rows), and
  /// with `bias` their bias Jacobians (ChainBiasJacobians).
  std::vector<common::RelativePoseConstraint> OdometryFactors(
      const SolveWindow& window, std::vector<OdometryBiasJacobians>* bias = nullptr);
  /// Brings the revisit grouping and the units (one cached constraint set per span) up to date
  /// with `closures`, regrouping only the suffix that differs from the last call's list, and
  /// drops the cache entries of the spans that changed; `keep`: the prefix that equals the last
  /// call's list. During the run (not `final`) a revisit that only grew keeps its estimate until
  /// it has grown by kRevisitRefreshRows (smoother.cc).
  void SyncUnits(const std::vector<common::LoopClosure>& closures, size_t keep, bool final);
  /// Row r between nodes r0 < r < r1 with poses p0, p1: the forward prediction from r0 and the
  /// backward prediction from r1 along the DR, blended by travelled distance.
  common::Pose2 Interpolate(int r0, const common::Pose2& p0, int r1, const common::Pose2& p1,
                            int r) const;
  /// Solves the graph over [0, last_row] with the given closures (the steps below).
  void Solve(int last_row, const std::vector<common::LoopClosure>& closures, bool final);
  /// The heading innovation of every revisit the last solve kept (odometry_calibration.h).
  std::vector<HeadingInnovation> HeadingInnovations() const;
  /// In a solve that frees every node: the variance factor of the revisits and, where it
  /// applies, the odometry's heading noise scaled by it (the row increments and cached odometry
  /// rebuilt); during the run only when the factor moved by kRecalibrationLogStep in ln f.
  void CalibrateHeadingNoise(bool final);
  /// Throws std::invalid_argument for a closure from `keep` on outside rows [0, last_row].
  void CheckClosures(const std::vector<common::LoopClosure>& closures, size_t keep,
                     int last_row) const;
  /// The first row of the solve's window: 0, or in a windowed re-solve the keyframe before the
  /// newest backend.incremental.window_nodes ones.
  int FirstWindowRow(int last_row, int spacing, bool final);
  /// What the stages of a solve over `window` share: the solver options, the odometry factors,
  /// the bias states and the loop units.
  StageSetup StageSetupOf(const SolveWindow& window, bool final);
  /// The bias states' start: the last solution's.
  std::vector<double> BiasStart(const BiasStates& bias) const;
  /// Keeps the last stage's solution (the held part of the last one stays).
  void StoreSolution(const SolveWindow& window, const BiasStates& bias, const PoseGraph& graph);
  SolveReport ReportOf(const StageResult& result, const GraphStages& stages, int last_row,
                       bool final, std::chrono::steady_clock::time_point solve_start) const;
  /// The final solve's outputs: the exported graph, loops(), closure_reports(), poses() and
  /// covariances().
  void ReportFinal(const std::vector<common::LoopClosure>& closures, const StageResult& result,
                   const GraphStages& stages);
  /// loops(), and per unit its tally in the graph (revisit_reports_' counts, weight, residual).
  void ReportLoops(const std::vector<common::LoopClosure>& closures, const StageResult& stage,
                   const GraphStages& stages);
  /// revisit_reports(): each unit's estimate, lane, status and reason (after ReportLoops).
  void ReportRevisits(const std::vector<common::LoopClosure>& closures, const GraphStages& stages);
  /// closure_reports(): each closure with its revisit's estimate and status.
  void ReportClosures(const std::vector<common::LoopClosure>& closures);
  /// BackendOptions::check_final_batch: FinalGraph's batch_check_* figures.
  void CheckFinalBatch(const StageResult& output, GraphStages* stages);
  /// Current estimate of a row's pose for the warm start.
  common::Pose2 WarmStart(int row) const;
  void RecoverRows(const std::vector<int>& node_rows, const std::vector<common::Pose2>& nodes,
                   const std::vector<Eigen::Matrix3d>* node_covariances);

  /// The rows a prior map holds (SetPriorMap): the drive's row 0.
  int HeldPrefix() const { return static_cast<int>(prior_poses_.size()); }
  /// Whether two rows lie in one drive (a prior map's drives and this one; without a map: yes).
  bool SameDrive(int a, int b) const;
  /// The final solve of a joint map (SetJointMap): every drive free.
  bool JointSolve(bool final) const { return final && joint_.has_value(); }

  BackendOptions options_;
  OdometryNoise noise_;             // the odometry's noise, heading scaled by heading_noise_factor_
  OdometryNoise configured_noise_;  // ... as configured
  int num_rows_;
  std::vector<common::DrRow> rows_;
  std::vector<common::Pose2> dr_;
  std::vector<UncertainPose2> increments_;         // [i]: row i in row i-1's frame (i >= 1)
  std::vector<double> travelled_;                  // cumulative distance per row [m]
  std::vector<UncertainPose2> keyframe_odometry_;  // [j]: keyframe j+1 in keyframe j's frame
  std::vector<OdometryBiasJacobians> keyframe_bias_;  // [j]: its bias Jacobians (when used)
  /// Keyed by row << 32 | matched_row; node-based, so references stay valid.
  std::unordered_map<uint64_t, ConstraintUnit> cache_;
  /// Revisits keyed by (first row, first matched row, last row, closure count).
  std::map<RevisitKey, ConstraintUnit> revisit_cache_;
  std::vector<ClosureKey> last_keys_;
  bool has_update_ = false;
  // Incremental bookkeeping of the closures as of the last Solve: their grouping into spans,
  // and per span its unit (cached constraints) and, for the revisit model, its cache key.
  /// Length of the common prefix of the current closure list (the last Update's) and the list
  /// of the last Solve.
  size_t unchanged_since_solve_ = 0;
  size_t last_size_ = 0;  // of the last Update's list
  RevisitGrouping grouping_;
  std::vector<ConstraintUnit*> units_;
  std::vector<RevisitKey> unit_keys_;
  /// Revisit cache entries no span uses, with the sync that let them go (SyncUnits).
  std::deque<std::pair<RevisitKey, int64_t>> retired_;
  int64_t syncs_ = 0;
  int last_full_keyframes_ = 0;  // keyframes of the last re-solve that freed them all
  // A prior map (SetPriorMap): its rows, held at its poses, and the drive's start prior.
  std::vector<common::Pose2> prior_poses_;  // one per row before the drive's row 0
  std::optional<UncertainPose2> start_prior_;
  std::optional<JointMap> joint_;  // SetJointMap

  // The last solution: node rows and their poses.
  std::vector<int> solved_rows_;
  std::vector<common::Pose2> solved_poses_;
  // ... and the constant heading-rate bias state.
  double solved_drift_ = 0.0;
  // The revisits' variance factor of the heading noise and the one applied (final solve).
  VarianceFactor heading_noise_estimate_;
  double heading_noise_factor_ = 1.0;

  std::vector<common::Pose2> poses_;
  std::vector<LoopReport> loops_;
  std::vector<ClosureReport> closure_reports_;
  std::vector<RevisitReport> revisit_reports_;
  std::vector<SolveReport> solves_;
  std::vector<Eigen::Matrix3d> covariances_;
  FinalGraph final_graph_;
};

}  // namespace wheelslam::backend
