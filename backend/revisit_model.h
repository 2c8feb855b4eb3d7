// From a revisit to relative-pose constraints ("the revisit model", backend/README.md).
//
// The front-end accepts closures row by row: while a particle drives over a stretch it mapped
// before, it accepts a closure (row i, matched row k) at many consecutive rows, k being the row
// that FIRST entered the particle's cell at i. All those closures share one error: the particle's
// own along-track misplacement (metres), the cell quantisation (a sawtooth of one cell) and the
// lane the vehicle drove in. Summing them as independent measurements makes one revisit pull like
// dozens; taking each as "relative pose zero" ignores the metre-level along-track offset, which on
// a curve is also a heading offset of several degrees.
//
// The revisit model therefore:
//  1. Groups a lineage's closures into revisits: in row order, a closure joins the open revisit
//     whose last closure is at most `max_gap_rows` before it and whose offset i - k differs from
//     its own by at most `max_offset_jump_rows` (a pass may match two older passes at once:
//     their closures interleave, each pass its own revisit).
//  2. Estimates ONE offset D per revisit (row i of the new pass is the place the old pass reached
//     at fractional row i - D) from the two passes' profiles over the revisit and
//     `profile_margin_rows` before it (search: +-lag_fraction x D0, in [min_lag_rows,
//     max_lag_rows]): the roll (the bank read by the wheel) and the path's
//     curvature (the DR heading increments, which locate a bend to a fraction of a row). The
//     profile log-likelihood with unknown noise variances,
//        L(D) = n / (2 tau_r) log SSR_roll(D) + n / (2 tau_k) log SSR_curv(D),
//     each tau the integrated autocorrelation time of that residual at the optimum (the number of
//     rows per independent sample), is minimised over integer D within +-max_lag_rows of the
//     closures' median offset; a parabola through the minimum gives the sub-row offset and its
//     curvature the std (at least the spread of exp(-L) over the search, so that a second minimum
//     widens it), times lag_std_scale (3, calibrated against the truth on the simulated scenarios,
//     evaluation/closure_study.py). Where the minimum is flat (L'' <= 0,
//     on the search boundary, or sigma_D beyond the fallback) the median offset is kept with
//     the fallback std: `fallback_along_std_m`, or `fallback_along_fraction` of the distance
//     between the passes where that is larger.
//  3. Rejects a revisit whose profiles do not support it (roll correlation below
//     `min_roll_correlation` at the estimated offset, or curvature residual above
//     `max_curvature_rms_deg` per row): the front-end's closure was a coincidence of the roll.
//  4. Places a constraint every `sample_spacing_rows` along the revisit (at least one): row s of
//     the new pass in the frame of the old pass at fractional row s - D is
//     (along 0, cross 0, heading 0), written as the fractional advance along the old pass from row
//     floor(s - D). Its marginal stds: along sigma_D (times the row step) and the offset's drift
//     away from the revisit's middle (`along_drift_fraction` of that distance), cross `cross_track_std_m`
//     (lane offset and wander between passes), heading `heading_std_deg` plus the along error
//     turned by the local curvature, plus the RMS variation of the passes' DR heading difference
//     within +-heading_window_rows (where the two passes take different lines, out of a tight
//     turn, their true headings differ at one place by as much). The along and cross errors are shared by every constraint of
//     the revisit, so each of its K constraints carries them with K times the variance: the
//     revisit's information does not grow with the number of closures or constraints.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <string>
#include <vector>

#include "common/angles.h"
#include "common/dr_types.h"
#include "common/loop_closure.h"
#include "common/pose2.h"

namespace wheelslam::backend {

/// The revisit model's parameters; Validate() (options.cc) checks those that are keys.
struct RevisitModelOptions {
  // The keys backend.revisit.* (pipeline/backend_config.cc): what a road and a driver make.
  /// Cross-track std between two passes of one lane [m] (lane-keeping wander, the lane's
  /// width; wider for a robot on a path, narrower on a rail track).
  double cross_track_std_m = 0.4;
  /// Heading std between two passes [rad] (backend.revisit.heading_std_deg).
  double heading_std_rad = common::DegToRad(0.3);
  /// Lane hypotheses of the final solve (lane_stage.h): a revisit may have driven the next lane,
  /// +-lane_width_m to the side of the matched pass [m]; 0: off (single-lane roads, paths).
  double lane_width_m = 3.5;
  /// Prior probability of a revisit in another lane (either side), in (0, 1).
  double lane_change_probability = 0.1;
  /// A revisit whose roll correlation at its offset is below this is inconsistent [-1, 1]
  /// (lower on roads whose bank barely varies).
  double min_roll_correlation = 0.5;

  // Calibrations, not keys: each measured on the simulated scenarios, Seq. 1 and the truth
  // (evaluation/closure_study.py); docs/experiments/backend-calibration.md gives the figures.
  /// A closure further than this after a revisit's last starts a new revisit [rows].
  int max_gap_rows = 12;
  /// Largest change of i - k within one revisit [rows] (a pass matching two older ones at once).
  int max_offset_jump_rows = 10;
  /// Not a key: the first row of each prior map's drive, then of this drive
  /// (Smoother::SetPriorMap); empty: no map. A revisit against a map (another drive, with its
  /// own distance scale, so that the revisit's offset drifts along it) ends after
  /// kPriorMapRevisitRows rows (revisit_model.cc), and its constraints stay within the drive it
  /// matched.
  std::vector<int> prior_map_starts;
  /// The offset is searched within +-lag_fraction x D0 rows of the closures' median offset D0
  /// (the particle's along-track misplacement is at most the drift between the two passes,
  /// 1-2 % of the distance for Wheel-INS), clamped to [min_lag_rows, max_lag_rows].
  double lag_fraction = 0.02;
  int min_lag_rows = 12;
  int max_lag_rows = 80;
  /// Rows before the revisit whose profiles are compared too.
  int profile_margin_rows = 60;
  /// One constraint every this many rows of a revisit.
  int sample_spacing_rows = 40;
  /// Rows of the box filter on the heading increments before they are compared (>= 1, odd).
  int curvature_smoothing_rows = 5;
  /// The smoothed heading increments are clamped to +-this before they are compared [rad/row].
  double curvature_clamp_rad = common::DegToRad(3.0);
  /// The offset's std from the profile likelihood times this (1 left the along errors 2.5-3.5 x
  /// their stds against the truth).
  double lag_std_scale = 3.0;
  /// Along std where the profiles do not locate the offset: the larger of
  /// `fallback_along_std_m` and `fallback_along_fraction` of the distance between the two passes
  /// (the particle's misplacement is the DR drift between them; 0.01 is half the +-2 % search
  /// bound, taken as 2 sigma). A 10 m std alone read 41 m errors as 4 sigma after a 3.9 km loop.
  double fallback_along_std_m = 10.0;
  double fallback_along_fraction = 0.01;
  /// Floor of the along std [m]: the revisits' along errors were 2-5 x stds below 0.2 m
  /// (evaluation/closure_study.py), about 1.3 x above.
  double min_along_std_m = 0.2;
  /// The true offset drifts along a revisit (the passes' path lengths differ: other lines through
  /// the bends, lane wander): a constraint this far from the revisit's middle [m] gets
  /// along_drift_fraction x that distance of along std more, shared by the revisit's constraints
  /// like its cross-track error. Measured against the truth
  /// (evaluation/closure_study.py, the slope of the constraints' along error across each
  /// revisit): RMS 0.32 % pooled over the scenarios (0.11-0.59 % each), 0.44 % on `car_route`,
  /// the real route's laps. 0: one offset for the whole revisit.
  double along_drift_fraction = 0.004;
  /// Half-width of the window around each constraint over which the two passes' DR heading
  /// difference is compared with its value at the constraint [rows]; its RMS variation there (the
  /// passes took different lines, e.g. out of a tight turn) is added to the heading variance.
  /// 0: off.
  int heading_window_rows = 10;
  /// Lane hypotheses: the choice is made again at the graph solved with it, and a revisit the
  /// solved graph leaves nearer its own lane goes back to it (max-mixture at the solution).
  bool verify_lanes = true;
  /// A revisit whose curvature residual at its offset is above this is inconsistent [rad/row].
  double max_curvature_rms_rad = common::DegToRad(0.5);
};

/// The drive that holds `row` among drives starting at `drive_starts` (ascending; e.g.
/// RevisitModelOptions::prior_map_starts): 0 before the first start, k after the k-th.
inline int DriveIndex(const std::vector<int>& drive_starts, int row) {
  return static_cast<int>(std::upper_bound(drive_starts.begin(), drive_starts.end(), row) -
                          drive_starts.begin());
}

/// The closures (indices into a lineage's list, ordered by row) that form one revisit.
struct RevisitSpan {
  std::vector<int> members;
  int first() const { return members.front(); }
  int last() const { return members.back(); }
  int size() const { return static_cast<int>(members.size()); }
};

std::vector<RevisitSpan> GroupRevisits(const std::vector<common::LoopClosure>& closures,
                                       const RevisitModelOptions& options);

/// GroupRevisits kept up to date while a lineage's closure list changes at its tail (new
/// closures, or a lineage switch that keeps the shared ancestry's prefix): the grouping of a
/// closure depends only on the closures before it, so the spans of a kept prefix stay, the
/// revisits still open at its end are found from the closures of its last max_gap_rows rows,
/// and only the changed suffix is grouped again. Cost per Update: the changed suffix plus
/// those few closures, not the list. The result equals GroupRevisits of the whole list
/// (tested).
class RevisitGrouping {
 public:
  /// `closures` is the new list; its first `keep` closures equal (row, matched_row) those of
  /// the list of the previous Update. `one_per_closure`: every closure its own span (the
  /// closure model).
  void Update(const std::vector<common::LoopClosure>& closures, size_t keep,
              const RevisitModelOptions& options, bool one_per_closure = false);
  const std::vector<RevisitSpan>& spans() const { return spans_; }
  /// Closures grouped (the last Update's list).
  size_t size() const { return rows_.size(); }
  /// Spans the last Update changed or added (ascending; indices into spans()); the spans it
  /// removed (the last ones, beyond spans().size()) are not listed.
  const std::vector<int>& changed() const { return changed_; }

 private:
  std::vector<RevisitSpan> spans_;
  std::vector<int> span_of_;  // closure index -> span index
  std::vector<int> rows_;     // closure rows, as of the last Update
  std::vector<int> offsets_;  // row - matched_row of each closure
  std::vector<int> changed_;

  /// Takes the closures from `keep` on out of their spans (and drops the spans left empty).
  void Truncate(size_t keep);
  /// The spans still open after the last closure grouped.
  std::vector<int> OpenSpans(const RevisitModelOptions& options) const;
  /// The open span a closure at `row` with offset `offset` joins (the smallest offset jump
  /// within max_offset_jump_rows), -1 for none; spans it finds closed leave `open`.
  int JoinedSpan(int row, int offset, const RevisitModelOptions& options,
                 std::vector<int>* open) const;
};

/// One constraint of a revisit.
struct RevisitConstraint {
  /// from = floor(s - D) of the old pass, to = s of the new pass; measurement and the graph's
  /// information (shared errors counted once per revisit).
  common::RelativePoseConstraint constraint;
  /// Stds of this measurement alone (along, cross, heading): what its error against the truth
  /// should show; the graph's information inflates the shared along/cross parts by `share`.
  Eigen::Vector3d marginal_std = Eigen::Vector3d::Zero();
  int share = 1;              ///< K, the constraints of its revisit
  /// The offset's along error (with its heading part, the curvature at the match) for one
  /// share: the graph's covariance holds `share` of it (pass_pairs.h may count more).
  Eigen::Matrix3d along_covariance = Eigen::Matrix3d::Zero();
  double matched_position = 0.0;  ///< s - D (fractional row of the old pass)
};

struct RevisitEstimate {
  int first_row = 0, last_row = 0;  ///< rows of the first and last closure
  int num_closures = 0;
  double initial_offset_rows = 0.0;  ///< median of i - k over the closures
  double offset_rows = 0.0;          ///< D
  double offset_std_m = 0.0;         ///< sigma_D times the row step
  double row_step_m = 0.5;           ///< mean row step of the revisit [m]
  bool located = false;              ///< the profiles located D (else the median was kept)
  /// Located only when searched again about its pass pair's joint offset (pass_pairs.h).
  bool pair_located = false;
  bool compared = false;  ///< the profiles were long enough to compare (else step 3 did not run)
  double roll_correlation = 0.0;     ///< Pearson correlation of the roll at D
  double curvature_rms_rad = 0.0;    ///< RMS difference of the smoothed heading increments at D
  bool inconsistent = false;         ///< rejected by the model (step 3)
  std::string reason;                ///< why, when inconsistent
  std::vector<RevisitConstraint> constraints;
};

/// Steps 2-4 for the closures of one span; `rows` are the DR rows (at least up to the newest
/// closure row) with their dead reckoning.
RevisitEstimate EstimateRevisit(const std::vector<common::LoopClosure>& closures, RevisitSpan span,
                                const std::vector<common::DrRow>& rows,
                                const RevisitModelOptions& options);

/// EstimateRevisit with the offset searched within +-half_width_rows of `center_offset_rows`
/// instead of about the closures' median (a pass pair's joint offset, pass_pairs.h); where the
/// profiles do not locate it there, the median offset is kept with the fallback std as before.
RevisitEstimate EstimateRevisitAt(const std::vector<common::LoopClosure>& closures,
                                  const RevisitSpan& span, const std::vector<common::DrRow>& rows,
                                  const RevisitModelOptions& options, double center_offset_rows,
                                  int half_width_rows);

/// The variance [index^2] of exp(-(L - L[k])) over the offsets of `cost` (L at each; k its
/// minimum): the spread a second minimum widens.
double LikelihoodSpread(const std::vector<double>& cost, int k);

/// The revisit's profile log-likelihood L (step 2) at the offsets median + delta, delta in
/// [-half_width_rows, half_width_rows] (element delta + half_width_rows); empty where the
/// profiles cannot be compared over that window.
std::vector<double> OffsetLikelihood(const std::vector<common::LoopClosure>& closures,
                                     const RevisitSpan& span,
                                     const std::vector<common::DrRow>& rows,
                                     const RevisitModelOptions& options, int half_width_rows);

}  // namespace wheelslam::backend
