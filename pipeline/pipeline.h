// The run of wheelslam as a library: DR rows in (streaming, one at a time, or a whole file),
// the Wheel-SLAM front-end on each row, the pose-graph back-end re-solved whenever the best
// lineage's closures change, and at the end the filter / best / smoothed trajectories, the
// closures and what the back-end made of them, and the best particle's terrain map. This is
// the one place that wires frontend/ and backend/; `wheelslam run` (apps/) is one caller, the
// Python module (python/) and C++ programs built against the installed library are others.
//
//   pipeline::PipelineOptions options = pipeline::LoadPipelineOptions("config/seq1.yaml");
//   pipeline::Pipeline run(options);
//   for (const common::DrRow& row : rows) run.AddRow(row);  // run.FilterPose() etc. meanwhile
//   const pipeline::PipelineResult result = run.Finish();
//
// The back-end's Ceres solver lives in the solver module libwheelslam_solver.so, loaded on the
// first row of a run with backend.enabled (backend/solver_module.h says where it is looked for);
// a program that links wheelslam::backend may pass MakeLinkedSmoother-style factories instead.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backend/smoother.h"
#include "common/dr_types.h"
#include "common/loop_closure.h"
#include "common/pose2.h"
#include "common/trajectory_io.h"
#include "frontend/draw_source.h"
#include "frontend/particle_filter.h"
#include "pipeline/pipeline_options.h"
#include "pipeline/prior_map_io.h"

namespace wheelslam::pipeline {

/// What a finished run produced. Every trajectory has one pose per processed row.
struct PipelineResult {
  common::Trajectory dead_reckoning;  ///< the DR rows integrated (the Wheel-INS baseline)
  common::Trajectory filter;          ///< the weighted mean of the particles, row by row
  common::Trajectory best;            ///< the final best particle's whole lineage
  common::Trajectory smoothed;        ///< the pose graph's solution (empty without the back-end)
  bool has_smoothed = false;          ///< backend.enabled
  /// The closures in the best particle's lineage, ordered by row. Localized in prior maps
  /// (input.prior_maps), every row of the results counts from this drive's row 0, and the maps'
  /// rows are the rows below it: row r < 0 is row r + map_times.size() of the maps' rows in turn.
  std::vector<common::LoopClosure> closures;
  std::vector<double> map_times;  ///< the time of each of the prior maps' rows, in turn
  std::vector<MapIdentity> prior_maps;  ///< input.prior_maps: which drives (prior_maps.csv)
  /// Where the results' frame sits on the earth (the KML / GeoJSON outputs): input.origin, or for
  /// a drive with one in a geo-referenced map the map's origin (its frame is the map's).
  std::optional<common::GeoOrigin> geo_origin;
  /// The best particle's terrain map (averaged bank angles), the prior maps' cells included.
  std::vector<frontend::TerrainCellRecord> terrain;
  /// With the back-end: each closure and what became of it, each revisit, each loop constraint
  /// of the final graph, every solve, and the per-row covariance (backend.compute_covariance).
  std::vector<backend::ClosureReport> closure_reports;
  std::vector<backend::RevisitReport> revisit_reports;  ///< revisits.csv
  std::vector<backend::LoopReport> loops;
  std::vector<backend::SolveReport> solves;
  std::vector<Eigen::Matrix3d> covariances;
  backend::FinalGraph graph;  ///< the final solve's pose graph (WriteFinalGraph)
  /// input.joint_prior_maps: the new map, each prior map's drive with its poses from the joint
  /// solve (in the order given; written to joint_map/K), and the new map's folder of each drive
  /// it was localized in (JointMapFolder, relative to the run's folder; a map not given before it:
  /// its folder as it was).
  struct JointMapDrive {
    std::string folder;                ///< the prior map's
    std::vector<common::DrRow> rows;   ///< its rows as read
    common::Trajectory smoothed;
    std::vector<MapIdentity> maps;
  };
  std::vector<JointMapDrive> joint_map;
  /// ... the maps' own closures in the joint solve, and those left out: against a map drive's
  /// own prior map that was not given before it.
  int joint_closures = 0, joint_left_out = 0;
  frontend::FilterStats stats;
  double final_neff = 0.0;
  int best_particle = 0;
  double best_weight = 0.0;
  int best_particle_closures = 0;  ///< closures the best particle accepted itself
  double seconds_frontend = 0.0;   ///< in AddRow, without the back-end
  double seconds_backend = 0.0;    ///< in the back-end's re-solves and final solve
};

/// Makes the back-end's smoother for the rows seen so far (backend::SolverModule::make_smoother's
/// signature). The default loads the solver module.
using SmootherFactory = std::function<std::unique_ptr<backend::SmootherInterface>(
    const backend::BackendOptions& options, const std::vector<common::DrRow>& rows, int num_rows,
    double initial_heading_rad, double distance_std_ratio, double heading_increment_std_rad)>;

class Pipeline {
 public:
  /// `source` names the rows in error messages (the DR file's path). Throws common::ConfigError
  /// for invalid options and common::DataError for unreadable replay files.
  explicit Pipeline(const PipelineOptions& options, std::string source = "rows",
                    SmootherFactory smoother_factory = nullptr);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// The caller will feed `rows` rows: reserves the histories, and checks up front that replayed
  /// draws (frontend.random.replay_*) cover them (common::DataError). Optional.
  void ExpectRows(int rows);
  /// Called for every correlation evaluation (loop_evaluations.csv); set before the first row.
  void SetEvaluationObserver(std::function<void(const frontend::LoopEvaluation&)> observer);

  /// Processes the next row: checks it (the DR file's rules, common::DataError naming the row),
  /// steps the filter and re-solves the pose graph when the best lineage's closures changed.
  /// Row 0 carries no motion; with input.heading_from_file its heading column is the initial
  /// heading. input.data_fraction and input.max_rows are the caller's (RowsToProcess).
  void AddRow(const common::DrRow& row);

  /// Rows processed so far.
  int rows() const { return rows_; }
  /// The filter's output of the newest row (the weighted mean). The live poses throw
  /// std::logic_error before the first row and after Finish().
  const common::Pose2& FilterPose() const;
  /// The filter's output of every row so far (until Finish(), which moves it to the result).
  const common::Trajectory& FilterTrajectory() const { return filter_; }
  /// The dead reckoning of the newest row.
  const common::Pose2& DeadReckoningPose() const { return dr_pose_; }
  /// The current best particle's pose and the closures of its lineage.
  common::Pose2 BestPose() const;
  std::vector<common::LoopClosure> BestLineageClosures() const;
  /// The back-end's current estimate of the newest row (the last re-solve carried along the
  /// odometry); the dead reckoning without the back-end or before its first solve.
  common::Pose2 SmoothedPose() const;

  /// Time spent so far in the front-end and in the back-end (its re-solves, and the lineage
  /// closures handed to it) [s].
  double seconds_frontend() const { return seconds_frontend_; }
  double seconds_backend() const { return seconds_backend_; }

  /// The final solve and the results; the pipeline takes no rows after it. Throws
  /// common::DataError with fewer than 2 rows.
  PipelineResult Finish();

 private:
  void Start(const common::DrRow& row0);
  /// The rows of `result` counted from the drive's row 0 (the prior maps' rows below it).
  void CountFromTheDrive(PipelineResult* result) const;
  /// With prior maps: the smoother over the maps' rows and row 0, held at the maps' poses.
  void StartSmootherInMaps(const common::DrRow& row0, int leading_rows);
  /// The smoother's factory: the caller's, or the solver module's (loaded on first use).
  SmootherFactory Factory() const;
  /// The observer as the filter calls it: rows counted from the drive's row 0.
  std::function<void(const frontend::LoopEvaluation&)> FilterObserver() const;

  PipelineOptions options_;
  std::string source_;
  SmootherFactory smoother_factory_;
  std::shared_ptr<const frontend::DrawSource> draws_;
  std::function<void(const frontend::LoopEvaluation&)> observer_;
  std::vector<MapDrive> maps_;  ///< input.prior_maps, read
  /// input.joint_prior_maps: the maps' closures in the maps' rows in turn (from 0, before the
  /// leading rows), their drives' starts (from the second), and each one's maps in the new map.
  std::vector<common::LoopClosure> joint_closures_;
  std::vector<backend::UncertainPose2> joint_starts_;
  std::vector<std::vector<MapIdentity>> joint_map_folders_;  // JointMapDrive::maps
  int joint_left_out_ = 0;
  double heading_from_origins_ = 0.0;  // [rad]: the drive's frame's north axis in the map's
  std::optional<common::GeoOrigin> geo_origin_;  // the map's, where StartFromTheOrigins applies
  /// Reads the maps' histories for a joint solve (input.joint_prior_maps).
  void ReadJointMap();
  /// input.origin in a geo-referenced map: the start from the two origins (geo_origin_).
  void StartFromTheOrigins();
  /// The index of the map given before map k that is the drive `map` names (its DR rows' hash
  /// where known, else its folder); -1 if none.
  int GivenBefore(const MapIdentity& map, size_t k) const;
  std::unique_ptr<frontend::ParticleFilter> particle_filter_;
  std::unique_ptr<backend::SmootherInterface> smoother_;
  int expected_rows_ = 0;
  int rows_ = 0;
  common::DrRow last_row_;
  double travelled_m_ = 0.0;
  common::Pose2 dr_pose_;
  common::Trajectory filter_;
  std::vector<common::Pose2> dead_reckoning_;
  uint64_t smoothed_history_ = 0;
  frontend::ParticleFilter::LineageClosureList lineage_;  // the last one given to the smoother
  double seconds_frontend_ = 0.0;
  double seconds_backend_ = 0.0;
  bool finished_ = false;
};

/// What RunPipeline reports after each row.
struct RunProgress {
  int done = 0;   ///< rows processed
  int total = 0;  ///< rows to process
  double seconds_frontend = 0.0;  ///< so far
  double seconds_backend = 0.0;   ///< so far (the final solve not yet)
};

/// The rows of a file as `wheelslam run` processes them: the first RowsToProcess() rows of
/// `dr` (at least 2, common::DataError otherwise), the map's extent checked before the work,
/// `progress` after each row. `dr.rows` must be valid (common::ValidateDrRows).
PipelineResult RunPipeline(const PipelineOptions& options, const common::DrSequence& dr,
                           std::function<void(const RunProgress&)> progress = nullptr,
                           std::function<void(const frontend::LoopEvaluation&)> observer = nullptr,
                           SmootherFactory smoother_factory = nullptr);

/// Reads the DR file of options.input.path (common::ReadDrFile) and runs it.
PipelineResult RunPipelineOnFile(const PipelineOptions& options);

}  // namespace wheelslam::pipeline
