// The run loop (pipeline.h): the front-end row by row, the back-end on every change of the best
// lineage's closures, the results at the end.
#include "pipeline/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "backend/solver_module.h"
#include "common/dead_reckoning.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/trajectory_io.h"

namespace wheelslam::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The map indexes cells with |k| < 1e9 (frontend/particle_filter.cc, CellIndex); a particle is
// at most the travelled distance, stretched by the motion noise (10 sigma), from the start.
void CheckMapExtent(const frontend::FrontendOptions& options, double travelled_m, int row,
                    const std::string& source) {
  const double extent = (1e9 - 1.0) * options.cell_size_m;
  const double reach = 1.0 + 10.0 * options.motion.distance_std_ratio;
  if (!(travelled_m * reach < extent)) {
    throw common::DataError(
        source + ": row " + std::to_string(row) +
        common::Format(": %.6g m travelled leaves the map's extent of %.6g m (1e9 cells of "
                       "frontend.map.cell_size_m = %g each way)",
                       travelled_m, extent, options.cell_size_m));
  }
}

void CheckReplayCoverage(const frontend::ReplayDrawSource& replay, const PipelineOptions& options,
                         int rows) {
  if (replay.RowsCovered() < static_cast<size_t>(rows)) {
    throw common::DataError(options.replay_normals + ": covers " +
                            std::to_string(replay.RowsCovered()) + " rows of " +
                            std::to_string(options.frontend.particles) + " particles; " +
                            std::to_string(rows) + " rows are processed");
  }
}

// A closure's rows counted from `first` (a drive's row 0 after prior maps' rows: theirs below 0).
void CountFrom(int first, common::LoopClosure* c) {
  c->row -= first;
  c->matched_row -= first;
}

// A start known exactly in a coordinate (its std 0) while others are not: the prior's std there.
constexpr double kExactStartStdM = 0.001;
constexpr double kExactStartStdRad = 1e-5;

// A drive's start as the back-end's prior: its pose, and where the start is drawn its covariance
// in the start's own frame (along and across its heading); zero where it is known exactly.
backend::UncertainPose2 StartPrior(const common::Pose2& pose, const frontend::StartOptions& s) {
  backend::UncertainPose2 start;
  start.pose = pose;
  if (s.drawn()) {
    // A prior needs every direction: a coordinate known exactly is tight there.
    const double sn = std::max(s.north_std_m, kExactStartStdM);
    const double se = std::max(s.east_std_m, kExactStartStdM);
    const double sh = std::max(s.heading_std, kExactStartStdRad);
    start.covariance.diagonal() << sn * sn, se * se, sh * sh;
    const double c = std::cos(pose.heading), sin = std::sin(pose.heading);
    Eigen::Matrix3d to_local = Eigen::Matrix3d::Identity();
    to_local.topLeftCorner<2, 2>() << c, sin, -sin, c;
    start.covariance = to_local * start.covariance * to_local.transpose();
  }
  return start;
}

}  // namespace

Pipeline::Pipeline(const PipelineOptions& options, std::string source,
                   SmootherFactory smoother_factory)
    : options_(options), source_(std::move(source)), smoother_factory_(std::move(smoother_factory)) {
  options_.frontend.Validate();
  if (options_.backend.enabled) options_.backend.Validate();
  for (const std::string& folder : options_.input.prior_maps) {
    maps_.push_back(ReadMapFolder(folder));
    for (size_t j = 0; j + 1 < maps_.size(); ++j) {
      if (maps_[j].dr_sha256 == maps_.back().dr_sha256) {
        throw common::ConfigError("input.prior_maps: " + maps_[j].folder + " and " + folder +
                                  " hold the same drive (the same DR rows): give it once");
      }
    }
  }
  if (options_.input.joint_prior_maps) ReadJointMap();
  if (!maps_.empty() && options_.input.origin) StartFromTheOrigins();
  if (!options_.replay_normals.empty()) {
    draws_ = std::make_shared<frontend::ReplayDrawSource>(
        options_.replay_normals, options_.replay_uniforms, options_.frontend.particles);
  }
}

Pipeline::~Pipeline() = default;

int Pipeline::GivenBefore(const MapIdentity& map, size_t k) const {
  for (size_t j = 0; j < k; ++j) {
    if (map.dr_sha256.empty() ? maps_[j].folder == map.folder
                              : maps_[j].dr_sha256 == map.dr_sha256) {
      return static_cast<int>(j);
    }
  }
  return -1;
}

void Pipeline::StartFromTheOrigins() {
  // A geo-referenced drive in a geo-referenced map: its start is where its origin lies in the
  // map's frame, its heading turned by the two frames' north axes.
  const std::optional<common::GeoOrigin> map = MapFrameOrigin(maps_[0].folder);
  if (!map) {
    throw common::ConfigError("input.origin: the prior map " + maps_[0].folder +
                              " is not geo-referenced (its run had no input.origin): the drive's "
                              "place in it is input.initial_pose's");
  }
  frontend::StartOptions& start = options_.frontend.start;
  if (start.north_m != 0.0 || start.east_m != 0.0) {
    throw common::ConfigError("input.initial_pose.north_m, east_m: with input.origin in a "
                              "geo-referenced map the start is the origin's place in it; leave "
                              "them out");
  }
  const common::Pose2 at = StartOfOrigin(*options_.input.origin, *map);
  start.north_m = at.north;
  start.east_m = at.east;
  heading_from_origins_ = at.heading;
  geo_origin_ = *map;
}

void Pipeline::ReadJointMap() {
  if (maps_.empty() || !options_.backend.enabled) {
    throw common::ConfigError("input.joint_prior_maps: true needs input.prior_maps (--prior-map) "
                              "and the back-end (backend.enabled: true)");
  }
  // Each map's rows in turn from 0; a map drive's closures against its own prior maps reach
  // them where they are among the maps given before it (the same folder).
  std::vector<int> first(maps_.size(), 0);
  for (size_t k = 1; k < maps_.size(); ++k) {
    first[k] = first[k - 1] + static_cast<int>(maps_[k - 1].rows.size());
  }
  for (size_t k = 0; k < maps_.size(); ++k) {
    const MapHistory history = ReadMapHistory(maps_[k]);
    // Its own maps: where each is among the maps given before it, and their rows (-1: unknown).
    std::vector<int> maps_of, rows_of;
    std::vector<MapIdentity>& new_maps = joint_map_folders_.emplace_back();
    bool lengths_known = true;
    for (const MapIdentity& m : history.maps) {
      maps_of.push_back(GivenBefore(m, k));
      const int given = maps_of.back();
      rows_of.push_back(given >= 0 ? static_cast<int>(maps_[given].rows.size()) : m.rows);
      lengths_known = lengths_known && rows_of.back() > 0;
      new_maps.push_back(given >= 0 ? MapIdentity{JointMapFolder(given + 1), rows_of.back(),
                                                  maps_[given].dr_sha256}
                                    : m);
    }
    // Its run's rows below 0: its maps' rows in turn, the last one at -1.
    const int own_maps_rows = std::accumulate(rows_of.begin(), rows_of.end(), 0);
    for (common::LoopClosure c : history.closures) {
      if (c.row >= static_cast<int>(maps_[k].rows.size())) {
        throw common::DataError(maps_[k].folder + "/loops.csv: row " + std::to_string(c.row) +
                                " beyond its map_rows.csv (" +
                                std::to_string(maps_[k].rows.size()) + " rows)");
      }
      int matched = -1;
      if (c.matched_row >= 0) {
        matched = first[k] + c.matched_row;
      } else if (lengths_known) {
        // The map it lies in; left out where that one was not given before this one.
        int offset = c.matched_row + own_maps_rows;
        for (size_t j = 0; j < rows_of.size() && offset >= 0; ++j) {
          if (offset < rows_of[j]) {
            if (maps_of[j] >= 0) matched = first[maps_of[j]] + offset;
            break;
          }
          offset -= rows_of[j];
        }
      }
      if (matched < 0) {
        ++joint_left_out_;
        continue;
      }
      c.row += first[k];
      c.matched_row = matched;
      joint_closures_.push_back(c);
    }
    if (k > 0) joint_starts_.push_back(StartPrior(history.start, history.start_stds));
  }
}

void Pipeline::ExpectRows(int rows) {
  if (rows <= 0) return;
  if (draws_) {
    CheckReplayCoverage(static_cast<const frontend::ReplayDrawSource&>(*draws_), options_, rows);
  }
  expected_rows_ = rows;
  filter_.times.reserve(rows);
  filter_.poses.reserve(rows);
  dead_reckoning_.reserve(rows);
  if (particle_filter_) particle_filter_->Reserve(rows);
  if (smoother_) smoother_->Reserve(rows);
}

void Pipeline::SetEvaluationObserver(std::function<void(const frontend::LoopEvaluation&)> observer) {
  observer_ = std::move(observer);
  if (particle_filter_) particle_filter_->SetEvaluationObserver(FilterObserver());
}

void Pipeline::Start(const common::DrRow& row0) {
  if (options_.input.heading_from_file) options_.frontend.initial_heading = row0.heading_increment;
  options_.frontend.initial_heading += heading_from_origins_;
  particle_filter_ = std::make_unique<frontend::ParticleFilter>(options_.frontend, draws_);
  int leading_rows = 0;
  if (!maps_.empty()) {
    frontend::PriorMap map = PriorMapOf(maps_);
    // With the back-end, the drive's row 0 falls on a keyframe of both spacings (the rows before
    // the maps belong to none).
    const int grid = options_.backend.enabled
                         ? std::lcm(options_.backend.keyframe_spacing_rows,
                                    options_.backend.final_keyframe_spacing_rows)
                         : 1;
    leading_rows = (grid - map.rows() % grid) % grid;
    map.leading_rows = leading_rows;
    try {
      particle_filter_->SetPriorMap(map);
    } catch (const std::out_of_range& e) {  // a map pose beyond the cells' range at this size
      throw common::DataError("input.prior_maps: a map pose beyond the map's range of cells (" +
                              std::string(e.what()) + ", frontend.map.cell_size_m = " +
                              common::Format("%g", options_.frontend.cell_size_m) + ")");
    }
  }
  if (expected_rows_ > 0) particle_filter_->Reserve(particle_filter_->first_row() + expected_rows_);
  if (observer_) particle_filter_->SetEvaluationObserver(FilterObserver());
  dr_pose_ = {options_.frontend.start.north_m, options_.frontend.start.east_m,
              common::WrapAngle(options_.frontend.initial_heading)};
  if (options_.backend.enabled && !maps_.empty()) {
    StartSmootherInMaps(row0, leading_rows);
  } else if (options_.backend.enabled) {
    // The back-end smooths the whole history each time the best lineage's closures change;
    // it starts with row 0 and grows with every row (SmootherInterface::AddRow).
    const std::vector<common::DrRow> first{row0};
    const SmootherFactory make = Factory();
    smoother_ = make(options_.backend, first, 1, options_.frontend.initial_heading,
                     options_.frontend.motion.distance_std_ratio,
                     options_.frontend.motion.heading_increment_std);
    if (dr_pose_.north != 0.0 || dr_pose_.east != 0.0) smoother_->SetStart(dr_pose_);
    if (expected_rows_ > 0) smoother_->Reserve(expected_rows_);
  }
}

void Pipeline::StartSmootherInMaps(const common::DrRow& row0, int leading_rows) {
  // The smoother's rows are the filter's: the leading rows (no motion), each map's rows (its row
  // 0 without its heading column: no odometry joins the drives), this drive's row 0.
  std::vector<common::DrRow> rows;
  std::vector<common::Pose2> held;
  rows.assign(leading_rows, {maps_[0].rows[0].time, 0.0, 0.0, 0.0});
  held.assign(leading_rows, maps_[0].poses[0]);
  std::vector<int> map_starts;
  for (const MapDrive& m : maps_) {
    map_starts.push_back(static_cast<int>(rows.size()));
    rows.insert(rows.end(), m.rows.begin(), m.rows.end());
    rows[rows.size() - m.rows.size()].heading_increment = 0.0;
    held.insert(held.end(), m.poses.begin(), m.poses.end());
  }
  const int first_row = static_cast<int>(rows.size());
  rows.push_back(row0);
  rows.back().heading_increment = 0.0;
  const SmootherFactory make = Factory();
  const frontend::FrontendOptions& f = options_.frontend;
  smoother_ = make(options_.backend, rows, first_row + 1, f.initial_heading,
                   f.motion.distance_std_ratio, f.motion.heading_increment_std);
  // Held at the start when it is known exactly.
  const backend::UncertainPose2 start = StartPrior(dr_pose_, f.start);
  smoother_->SetPriorMap(first_row, std::move(held), start, std::move(map_starts));
  if (options_.input.joint_prior_maps) {
    backend::JointMap joint;
    joint.closures = joint_closures_;
    for (common::LoopClosure& c : joint.closures) {
      c.row += leading_rows;
      c.matched_row += leading_rows;
    }
    joint.starts = joint_starts_;
    smoother_->SetJointMap(std::move(joint));
  }
  if (expected_rows_ > 0) smoother_->Reserve(first_row + expected_rows_);
}

void Pipeline::AddRow(const common::DrRow& row) {
  if (finished_) throw std::logic_error("Pipeline::AddRow after Finish");
  const int i = rows();
  common::ValidateDrRow(row, i > 0 ? &last_row_ : nullptr, static_cast<size_t>(i), source_);
  const double travelled_m = travelled_m_ + row.distance;
  CheckMapExtent(options_.frontend, travelled_m, i, source_);
  if (draws_ && static_cast<const frontend::ReplayDrawSource&>(*draws_).RowsCovered() <=
                    static_cast<size_t>(i)) {
    CheckReplayCoverage(static_cast<const frontend::ReplayDrawSource&>(*draws_), options_, i + 1);
  }
  const auto t0 = Clock::now();
  if (i == 0) {
    Start(row);
  } else {
    common::DeadReckoningStep(row.distance, row.heading_increment, &dr_pose_);
    if (smoother_) smoother_->AddRow(row);
  }
  try {
    particle_filter_->Step(row);
  } catch (const std::out_of_range& e) {  // the map's extent (CheckMapExtent bounds it first)
    throw common::DataError(source_ + ": row " + std::to_string(i) + ": " + e.what() +
                            " (frontend.map.cell_size_m = " +
                            common::Format("%g", options_.frontend.cell_size_m) + ")");
  }
  last_row_ = row;
  travelled_m_ = travelled_m;
  filter_.times.push_back(row.time);
  filter_.poses.push_back(particle_filter_->WeightedMean());
  dead_reckoning_.push_back(dr_pose_);
  ++rows_;
  double seconds_backend = 0.0;
  if (smoother_) {
    const int best = particle_filter_->BestParticle();
    const uint64_t history = particle_filter_->ClosureHistoryId(best);
    if (history != smoothed_history_) {  // new closures or another lineage
      const auto t_backend = Clock::now();
      // Only the closures after the newest one shared with the last list are read and
      // compared: the cost of a change is its suffix, not the lineage.
      const size_t kept = particle_filter_->UpdateLineageClosures(best, &lineage_);
      smoother_->Update(particle_filter_->first_row() + i, lineage_.closures, kept);
      seconds_backend = Since(t_backend);
      smoothed_history_ = history;
    }
  }
  seconds_backend_ += seconds_backend;
  seconds_frontend_ += Since(t0) - seconds_backend;
}

const common::Pose2& Pipeline::FilterPose() const {
  if (finished_) throw std::logic_error("Pipeline::FilterPose after Finish (see its result)");
  if (filter_.poses.empty()) throw std::logic_error("Pipeline::FilterPose before the first row");
  return filter_.poses.back();
}

common::Pose2 Pipeline::BestPose() const {
  if (!particle_filter_) throw std::logic_error("Pipeline::BestPose before the first row");
  return particle_filter_->Pose(particle_filter_->BestParticle());
}

SmootherFactory Pipeline::Factory() const {
  return smoother_factory_ ? smoother_factory_
                           : SmootherFactory(backend::LoadSolverModule().make_smoother);
}

std::vector<common::LoopClosure> Pipeline::BestLineageClosures() const {
  if (!particle_filter_) return {};
  std::vector<common::LoopClosure> closures =
      particle_filter_->LineageClosures(particle_filter_->BestParticle());
  // Rows from the drive's row 0 (the prior maps' below it), as Finish() gives them.
  for (common::LoopClosure& c : closures) CountFrom(particle_filter_->first_row(), &c);
  return closures;
}

common::Pose2 Pipeline::SmoothedPose() const {
  if (finished_) throw std::logic_error("Pipeline::SmoothedPose after Finish (see its result)");
  if (filter_.poses.empty()) throw std::logic_error("Pipeline::SmoothedPose before the first row");
  return smoother_ ? smoother_->Estimate(particle_filter_->first_row() + rows() - 1) : dr_pose_;
}

PipelineResult Pipeline::Finish() {
  if (finished_) throw std::logic_error("Pipeline::Finish called twice");
  if (rows() < 2) {
    throw common::DataError(source_ + ": " + std::to_string(rows()) +
                            " rows processed; at least 2 are needed (row 0 carries no motion)");
  }
  finished_ = true;
  const frontend::ParticleFilter& filter = *particle_filter_;
  PipelineResult result;
  const int best = filter.BestParticle();
  if (smoother_) {
    const auto t_backend = Clock::now();
    smoother_->Finish(filter.LineageClosures(best));
    seconds_backend_ += Since(t_backend);
  }
  result.filter = std::move(filter_);
  result.dead_reckoning = {result.filter.times, std::move(dead_reckoning_)};
  frontend::ParticleFilter::Lineage lineage = filter.ReplayLineage(best);
  result.best = {result.filter.times, std::move(lineage.poses)};
  result.terrain = std::move(lineage.terrain);
  result.closures = filter.LineageClosures(best);
  if (smoother_) {
    result.has_smoothed = true;
    result.smoothed = {result.filter.times, smoother_->poses()};
    result.closure_reports = smoother_->closure_reports();
    result.revisit_reports = smoother_->revisit_reports();
    result.loops = smoother_->loops();
    result.solves = smoother_->solves();
    result.covariances = smoother_->covariances();
    result.graph = smoother_->final_graph();
  }
  if (smoother_ && options_.input.joint_prior_maps) {
    // The new map: each map drive's rows of the joint solution.
    int row = particle_filter_->first_row();
    for (const MapDrive& m : maps_) row -= static_cast<int>(m.rows.size());
    for (size_t k = 0; k < maps_.size(); ++k) {
      const MapDrive& m = maps_[k];
      PipelineResult::JointMapDrive& drive = result.joint_map.emplace_back();
      drive.folder = m.folder;
      drive.rows = m.rows;
      for (const common::DrRow& r : m.rows) drive.smoothed.times.push_back(r.time);
      drive.smoothed.poses.assign(result.smoothed.poses.begin() + row,
                                  result.smoothed.poses.begin() + row + m.rows.size());
      row += static_cast<int>(m.rows.size());
      drive.maps = joint_map_folders_[k];
    }
  }
  for (const MapDrive& m : maps_) result.prior_maps.push_back(IdentityOf(m));
  result.geo_origin = geo_origin_ ? geo_origin_ : options_.input.origin;
  result.joint_closures = static_cast<int>(joint_closures_.size());
  result.joint_left_out = joint_left_out_;
  if (!maps_.empty()) CountFromTheDrive(&result);
  result.stats = filter.stats();
  result.final_neff = filter.Neff();
  result.best_particle = best;
  result.best_weight = filter.Weight(best);
  result.best_particle_closures = filter.ClosureCount(best);
  result.seconds_frontend = seconds_frontend_;
  result.seconds_backend = seconds_backend_;
  return result;
}

std::function<void(const frontend::LoopEvaluation&)> Pipeline::FilterObserver() const {
  const int first = particle_filter_->first_row();
  if (first == 0 || !observer_) return observer_;
  // Rows from the drive's row 0; the prior maps' rows below it.
  return [first, observer = observer_](const frontend::LoopEvaluation& e) {
    frontend::LoopEvaluation d = e;
    d.row -= first;
    d.revisit_row -= first;
    observer(d);
  };
}

void Pipeline::CountFromTheDrive(PipelineResult* result) const {
  const int first = particle_filter_->first_row();
  for (const MapDrive& m : maps_) {
    for (const common::DrRow& r : m.rows) result->map_times.push_back(r.time);
  }
  for (common::LoopClosure& c : result->closures) CountFrom(first, &c);
  for (frontend::TerrainCellRecord& cell : result->terrain) cell.first_row -= first;
  if (!result->has_smoothed) return;
  // The smoother's rows are the filter's.
  std::vector<common::Pose2>& smoothed = result->smoothed.poses;
  smoothed.erase(smoothed.begin(), smoothed.begin() + first);
  if (!result->covariances.empty()) {
    result->covariances.erase(result->covariances.begin(), result->covariances.begin() + first);
  }
  for (backend::ClosureReport& r : result->closure_reports) {
    CountFrom(first, &r.closure);
    r.matched_position -= first;
  }
  for (backend::RevisitReport& r : result->revisit_reports) {
    r.first_row -= first;
    r.last_row -= first;
    r.old_first_row -= first;
    r.old_last_row -= first;
  }
  for (backend::LoopReport& l : result->loops) {
    CountFrom(first, &l.closure);
    l.matched_row -= first;
    l.from_row -= first;
    l.to_row -= first;
  }
  for (backend::SolveReport& r : result->solves) r.row -= first;
  for (int& row : result->graph.node_rows) row -= first;
  if (result->graph.batch_check_row >= 0) result->graph.batch_check_row -= first;
}

PipelineResult RunPipeline(const PipelineOptions& options, const common::DrSequence& dr,
                           std::function<void(const RunProgress&)> progress,
                           std::function<void(const frontend::LoopEvaluation&)> observer,
                           SmootherFactory smoother_factory) {
  const int num_rows = RowsToProcess(options.input, dr.rows.size());
  if (num_rows < 2) {
    throw common::DataError(
        dr.source + ": " + std::to_string(dr.rows.size()) +
        common::Format(" rows with input.data_fraction %g", options.input.data_fraction) +
        (options.input.max_rows > 0 ? " and input.max_rows " + std::to_string(options.input.max_rows)
                                    : std::string()) +
        " leave " + std::to_string(num_rows) + " rows; at least 2 are needed");
  }
  double travelled = 0.0;  // before the work: the rows beyond the map's extent
  for (int i = 0; i < num_rows; ++i) {
    travelled += dr.rows[i].distance;
    CheckMapExtent(options.frontend, travelled, i, dr.source);
  }
  Pipeline pipeline(options, dr.source, std::move(smoother_factory));
  pipeline.ExpectRows(num_rows);
  if (observer) pipeline.SetEvaluationObserver(std::move(observer));
  for (int i = 0; i < num_rows; ++i) {
    pipeline.AddRow(dr.rows[i]);
    if (progress) {
      progress({i + 1, num_rows, pipeline.seconds_frontend(), pipeline.seconds_backend()});
    }
  }
  return pipeline.Finish();
}

PipelineResult RunPipelineOnFile(const PipelineOptions& options) {
  if (options.input.path.empty()) {
    throw common::ConfigError("input.path: no DR file (set it or use --input)");
  }
  return RunPipeline(options, common::ReadDrFile(options.input.path, options.input.dr));
}

}  // namespace wheelslam::pipeline
