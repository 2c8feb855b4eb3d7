// `wheelslam run`: the front-end (and, when enabled, the pose-graph back-end) on a DR file, or
// on raw wheel-IMU data through Wheel-INS first (--imu), writing the output folder of
// interfaces.md. Owns console output: progress on stderr.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/backend_options.h"
#include "apps/command.h"
#include "apps/frontend_options.h"
#include "apps/ins_options.h"
#include "apps/run_geo_outputs.h"
#include "backend/smoother.h"
#include "backend/smoother_io.h"
#include "backend/solver_module.h"
#include "common/config.h"
#include "common/dead_reckoning.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/memory.h"
#include "common/output_set.h"
#include "common/paths.h"
#include "common/trajectory_io.h"
#include "frontend/draw_source.h"
#include "frontend/particle_filter.h"
#include "ins/dr_resampler.h"
#include "ins/imu_reader.h"
#include "ins/nav_io.h"
#include "ins/wheel_ins.h"

namespace wheelslam::apps {
namespace {

using common::Format;
using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct RunArguments {
  std::string config_path;
  std::optional<std::string> input_path;
  std::string imu_path;         ///< raw wheel IMU: Wheel-INS makes the DR rows
  std::string ins_config_path;  ///< its keys (ins:), else the run config's ins: section
  std::optional<std::string> output_dir;
  std::optional<int> seed;
  std::optional<int> particles;
  std::optional<std::string> columns;  ///< --columns: shorthand for input.columns
  std::vector<std::string> overrides;
  bool trace = false;
  bool quiet = false;
};

/// Progress on stderr, throttled: a rewritten line on a terminal, 10 % steps otherwise.
class Progress {
 public:
  Progress(bool enabled, int total) : enabled_(enabled), total_(total), tty_(isatty(2) != 0) {}
  void Update(int done) {
    if (!enabled_) return;
    const int percent = static_cast<int>(100.0 * done / total_);
    if (tty_) {
      const auto now = Clock::now();
      if (done != total_ && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      std::fprintf(stderr, "\rwheelslam run: %3d%% (row %d/%d)", percent, done, total_);
      if (done == total_) std::fprintf(stderr, "\n");
    } else if (percent >= next_percent_ || done == total_) {
      std::fprintf(stderr, "wheelslam run: %d%% (row %d/%d)\n", percent, done, total_);
      next_percent_ = percent / 10 * 10 + 10;
    }
  }

 private:
  bool enabled_;
  int total_;
  bool tty_;
  int next_percent_ = 10;
  Clock::time_point last_{};
};

nlohmann::json YamlToJson(const YAML::Node& node) {
  if (node.IsMap()) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& kv : node) j[kv.first.as<std::string>()] = YamlToJson(kv.second);
    return j;
  }
  if (node.IsSequence()) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& v : node) j.push_back(YamlToJson(v));
    return j;
  }
  if (!node.IsScalar()) return nullptr;
  const std::string s = node.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  char* end = nullptr;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0') return i;
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return d;
  return s;
}

// trajectories.csv: row, time, then north, east, heading of each named trajectory.
void WriteTrajectoriesCsv(
    std::ostream& out,
    const std::vector<std::pair<std::string, const common::Trajectory*>>& columns) {
  common::TextWriter csv(out);
  csv.Text("row,time");
  for (const auto& [name, trajectory] : columns) {
    csv.Text("," + name + "_north," + name + "_east," + name + "_heading");
  }
  csv.Char('\n');
  const common::Trajectory& first = *columns.front().second;
  for (size_t i = 0; i < first.size(); ++i) {
    csv.Int(static_cast<long long>(i));
    csv.Char(',');
    csv.Fixed(first.times[i], 6);
    for (const auto& column : columns) {
      const common::Pose2& p = column.second->poses[i];
      csv.Char(',');
      csv.Fixed(p.north, 9);
      csv.Char(',');
      csv.Fixed(p.east, 9);
      csv.Char(',');
      csv.Fixed(p.heading, 12);
    }
    csv.Char('\n');
  }
}

// loops.csv without the back-end: the best lineage's closures as accepted.
void WriteClosuresCsv(std::ostream& csv, const std::vector<common::LoopClosure>& closures,
                      const std::vector<common::DrRow>& rows) {
  csv << "row,time,matched_row,matched_time,correlation,n_above\n";
  for (const common::LoopClosure& c : closures) {
    csv << c.row << Format(",%.6f,", rows[c.row].time) << c.matched_row
        << Format(",%.6f,%.12f,", rows[c.matched_row].time, c.correlation) << c.n_above << '\n';
  }
}

// covariance_smoothed.csv: the upper triangle of each row's (north, east, heading) covariance.
std::string CovarianceCsv(const std::vector<double>& times,
                          const std::vector<Eigen::Matrix3d>& covariances) {
  std::string csv = "row,time,cov_nn,cov_ne,cov_nh,cov_ee,cov_eh,cov_hh\n";
  for (size_t i = 0; i < times.size() && i < covariances.size(); ++i) {
    const Eigen::Matrix3d& c = covariances[i];
    csv += std::to_string(i) + ',';
    common::AppendFixed(&csv, times[i], 6);
    for (const double v : {c(0, 0), c(0, 1), c(0, 2), c(1, 1), c(1, 2), c(2, 2)}) {
      csv += ',';
      common::AppendGeneral(&csv, v, 9);
    }
    csv += '\n';
  }
  return csv;
}

void WriteTerrainCsv(std::ostream& csv, const std::vector<frontend::TerrainCellRecord>& cells) {
  csv << "cell_north,cell_east,center_north,center_east,bank,visits,first_row\n";
  for (const frontend::TerrainCellRecord& c : cells) {
    csv << c.cell_north << ',' << c.cell_east
        << Format(",%.3f,%.3f,%.9f,", c.center_north, c.center_east, c.bank) << c.visits << ','
        << c.first_row << '\n';
  }
}

// The back-end's counts, totals and per-solve arrays in summary.json.
void AddBackendSummary(const backend::SmootherInterface& smoother, nlohmann::json* summary,
                       nlohmann::json* warnings) {
  const backend::SolveStatistics solve = backend::SummarizeSolves(smoother.solves());
  (*summary)["counts"]["loop_constraints"] = solve.num_loops;
  (*summary)["counts"]["loop_constraints_rejected"] = solve.num_rejected;
  (*summary)["counts"]["optimizations"] = solve.solves;
  nlohmann::json rows = nlohmann::json::array(), iterations = nlohmann::json::array(),
                 seconds = nlohmann::json::array();
  for (const backend::SolveReport& r : smoother.solves()) {
    rows.push_back(r.row);
    iterations.push_back(r.iterations);
    seconds.push_back(r.seconds);
  }
  (*summary)["backend"] = {{"solves", solve.solves},
                           {"iterations", solve.iterations},
                           {"max_iterations_per_solve", solve.max_iterations},
                           {"not_converged", solve.not_converged},
                           {"seconds", solve.seconds},
                           {"max_solve_seconds", solve.max_seconds},
                           {"final_solve_seconds", solve.final_seconds},
                           {"final_iterations", solve.final_iterations},
                           {"num_nodes", solve.num_nodes},
                           {"solve_rows", rows},
                           {"solve_iterations", iterations},
                           {"solve_seconds", seconds}};
  if (solve.not_converged > 0) {
    warnings->push_back(std::to_string(solve.not_converged) +
                        " back-end solves stopped at their iteration cap");
  }
}

int Run(const RunArguments& args) {
  const auto t_start = Clock::now();
  // Config: file, then --set in order, then the shorthands; unknown keys are errors.
  common::CheckInputPath(args.config_path, "--config");
  if (args.input_path) common::CheckInputPath(*args.input_path, "--input");
  common::Config config = common::Config::FromFile(args.config_path);
  for (const std::string& assignment : args.overrides) config.Override(assignment);
  if (args.particles) config.Override("frontend.particles=" + std::to_string(*args.particles));
  if (args.seed) config.Override("frontend.seed=" + std::to_string(*args.seed));
  if (args.columns) config.Override("input.columns=" + *args.columns);
  RunOptions options = ReadRunOptions(config);
  const backend::BackendOptions backend_options = ReadBackendOptions(config);
  std::optional<ins::InsOptions> ins_options;
  if (!args.imu_path.empty()) {
    if (args.ins_config_path.empty()) {
      ins_options = ReadInsOptions(&config);
    } else {
      common::Config ins_config = common::Config::FromFile(args.ins_config_path);
      ins_options = ReadInsOptions(&ins_config);
      ins_config.CheckAllKeysUsed();
    }
  }
  config.CheckAllKeysUsed();
  if (args.input_path) {
    options.input.path = std::filesystem::absolute(*args.input_path).lexically_normal().string();
    config.RecordEffective("input.path", YAML::Node(options.input.path));
  }
  if (options.input.path.empty() && !ins_options) {
    throw common::ConfigError(config.source() + ": key input.path: no DR file (set it or use --input)");
  }
  if (ins_options) {
    common::CheckInputPath(args.imu_path, "--imu");
  } else {
    common::CheckInputPath(options.input.path, "input.path");
  }
  if (!options.replay_normals.empty()) {
    common::CheckInputPath(options.replay_normals, "frontend.random.replay_normals");
    common::CheckInputPath(options.replay_uniforms, "frontend.random.replay_uniforms");
  }
  // The output folder is checked (and its hidden sibling created) before any work; it replaces
  // the previous folder as a whole at the end, or nothing changes.
  const std::string output_dir =
      args.output_dir ? *args.output_dir
                      : "runs/" + std::filesystem::path(args.config_path).stem().string();
  common::OutputSet out(output_dir, "summary.json");

  // Memory, before the work (a binary file's rows are known from its size): the front-end keeps
  // about 16 bytes per particle and row (closure and resampling histories, copy-on-write map
  // cells; 18 measured on the campus scenario at 1000 and 4000 particles), two correlation
  // windows per particle, and about 400 bytes per row (input, histories, trajectories, outputs).
  const auto rows_to_process = [&](double rows_in_file) {
    double rows = std::floor(rows_in_file * options.input.data_fraction);
    if (options.input.max_rows > 0) rows = std::min(rows, static_cast<double>(options.input.max_rows));
    return rows;
  };
  const auto check_memory = [&](double rows_in_file) {
    const double rows = rows_to_process(rows_in_file);
    const double particles = options.frontend.particles;
    const double estimate = 32.0 * rows_in_file + 400.0 * rows + 16.0 * particles * rows +
                            particles * (256.0 + 16.0 * options.frontend.loop.window);
    common::CheckMemory(estimate, config.source() + ": key frontend.particles",
                        Format("%d particles x %.0f rows (input.max_rows, input.data_fraction)",
                               options.frontend.particles, rows));
  };
  {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(options.input.path, ec);
    if (!ins_options && !ec && !common::IsTextDrFile(options.input.path)) {
      check_memory(static_cast<double>(bytes / 32));
    }
  }

  // Input.
  const auto t_read = Clock::now();
  std::optional<ins::InsResult> ins_result;
  common::DrSequence dr;
  if (ins_options) {  // Wheel-INS first: raw IMU -> navigation -> DR rows
    const ins::ImuData imu = ins::ReadImuFile(args.imu_path, ins_options->file);
    ins_result = ins::RunWheelIns(imu, *ins_options);
    dr.source = args.imu_path;
    dr.rows = ins::ResampleToDr(ins_result->track, ins_options->output, args.imu_path);
  } else {
    dr = common::ReadDrFile(options.input.path, options.input.dr);
  }
  check_memory(static_cast<double>(dr.rows.size()));
  int num_rows = static_cast<int>(rows_to_process(static_cast<double>(dr.rows.size())));
  if (num_rows < 2) {
    throw common::DataError(dr.source + ": " + std::to_string(dr.rows.size()) +
                            " rows with data_fraction " +
                            std::to_string(options.input.data_fraction) + " leave " +
                            std::to_string(num_rows) + " rows; at least 2 are needed");
  }
  if (options.input.heading_from_file) options.frontend.initial_heading = dr.rows[0].heading_increment;
  {
    // The map indexes cells with |k| < 1e9 (frontend/particle_filter.cc, CellIndex); a particle
    // is at most the travelled distance, stretched by the motion noise (10 sigma), from the start.
    const double extent = (1e9 - 1.0) * options.frontend.cell_size_m;
    const double reach = 1.0 + 10.0 * options.frontend.motion.distance_std_ratio;
    double travelled = 0.0;
    for (int i = 0; i < num_rows; ++i) {
      travelled += dr.rows[i].distance;
      if (!(travelled * reach < extent)) {
        throw common::DataError(
            dr.source + ": row " + std::to_string(i) +
            Format(": %.6g m travelled leaves the map's extent of %.6g m (1e9 cells of "
                   "frontend.map.cell_size_m = %g each way)",
                   travelled, extent, options.frontend.cell_size_m));
      }
    }
  }
  std::shared_ptr<const frontend::DrawSource> draws;
  if (!options.replay_normals.empty()) {
    auto replay = std::make_shared<frontend::ReplayDrawSource>(
        options.replay_normals, options.replay_uniforms, options.frontend.particles);
    if (replay->RowsCovered() < static_cast<size_t>(num_rows)) {
      throw common::DataError(options.replay_normals + ": covers " +
                              std::to_string(replay->RowsCovered()) + " rows of " +
                              std::to_string(options.frontend.particles) + " particles; " +
                              std::to_string(num_rows) + " rows are processed");
    }
    draws = replay;
  }
  const double seconds_read = Since(t_read);

  std::ostream* trace = nullptr;
  if (args.trace) {
    trace = &out.Open("loop_evaluations.csv");
    *trace << "row,particle,revisit_row,corr,window_fill,n_above,accepted,weight\n";
  }

  frontend::ParticleFilter filter(options.frontend, draws);
  filter.Reserve(num_rows);
  if (trace != nullptr) {
    filter.SetEvaluationObserver([trace](const frontend::LoopEvaluation& e) {
      std::string line = std::to_string(e.row) + ',' + std::to_string(e.particle) + ',' +
                         std::to_string(e.revisit_row) + ',';
      if (std::isnan(e.correlation)) {
        line += "nan";
      } else {
        common::AppendFixed(&line, e.correlation, 12);
      }
      line += ',' + std::to_string(e.window_fill) + ',' + std::to_string(e.n_above) + ',' +
              (e.accepted ? '1' : '0') + ',';
      common::AppendGeneral(&line, e.weight, 15);
      line += '\n';
      *trace << line;
    });
  }
  common::Trajectory filtered;
  filtered.times.reserve(num_rows);
  filtered.poses.reserve(num_rows);
  // The back-end smooths the whole history each time the best lineage's closures change.
  std::unique_ptr<backend::SmootherInterface> smoother;
  if (backend_options.enabled) {
    smoother = backend::LoadSolverModule().make_smoother(  // Ceres lives in the module
        backend_options, dr.rows, num_rows, options.frontend.initial_heading,
        options.frontend.motion.distance_std_ratio, options.frontend.motion.heading_increment_std);
  }
  uint64_t smoothed_history = 0;
  double seconds_backend = 0.0;
  Progress progress(!args.quiet, num_rows);
  const auto t_filter = Clock::now();
  for (int i = 0; i < num_rows; ++i) {
    try {
      filter.Step(dr.rows[i]);
    } catch (const std::out_of_range& e) {  // the map's extent (CheckMapExtent bounds it first)
      throw common::DataError(dr.source + ": row " + std::to_string(i) + ": " + e.what() +
                              " (frontend.map.cell_size_m = " +
                              Format("%g", options.frontend.cell_size_m) + ")");
    }
    filtered.times.push_back(dr.rows[i].time);
    filtered.poses.push_back(filter.WeightedMean());
    if (smoother) {
      const int best_now = filter.BestParticle();
      const uint64_t history = filter.ClosureHistoryId(best_now);
      if (history != smoothed_history) {  // new closures or another lineage
        const auto t_backend = Clock::now();
        smoother->Update(i, filter.LineageClosures(best_now));
        seconds_backend += Since(t_backend);
        smoothed_history = history;
      }
    }
    progress.Update(i + 1);
  }
  if (smoother) {
    const auto t_backend = Clock::now();
    smoother->Finish(filter.LineageClosures(filter.BestParticle()));
    seconds_backend += Since(t_backend);
  }
  const double seconds_filter = Since(t_filter) - seconds_backend;

  // Results.
  const auto t_write = Clock::now();
  const int best = filter.BestParticle();
  common::Trajectory dead_reckoning{filtered.times,
                                    common::IntegrateDeadReckoning(dr.rows, num_rows,
                                                                   options.frontend.initial_heading)};
  const frontend::ParticleFilter::Lineage lineage = filter.ReplayLineage(best);
  common::Trajectory best_trajectory{filtered.times, lineage.poses};
  const std::vector<common::LoopClosure> closures = filter.LineageClosures(best);

  common::Trajectory smoothed;
  if (smoother) smoothed = {filtered.times, smoother->poses()};
  std::vector<std::pair<std::string, const common::Trajectory*>> columns = {
      {"dr", &dead_reckoning}, {"filter", &filtered}, {"best", &best_trajectory}};
  if (smoother) columns.push_back({"smoothed", &smoothed});
  // The large text files are written on two threads (a few MB of numbers for long runs).
  std::ostream& dr_tum = out.Open("trajectory_dr.tum");
  std::ostream& filter_tum = out.Open("trajectory_filter.tum");
  std::ostream& best_tum = out.Open("trajectory_best.tum");
  std::ostream* smoothed_tum = smoother ? &out.Open("trajectory_smoothed.tum") : nullptr;
  std::ostream& trajectories_csv = out.Open("trajectories.csv");
  std::exception_ptr writer_error;
  std::thread writer([&] {
    try {
      WriteTrajectoriesCsv(trajectories_csv, columns);
      if (smoothed_tum != nullptr) common::WriteTum(*smoothed_tum, smoothed);
    } catch (...) {
      writer_error = std::current_exception();
    }
  });
  try {
    common::WriteTum(dr_tum, dead_reckoning);
    common::WriteTum(filter_tum, filtered);
    common::WriteTum(best_tum, best_trajectory);
  } catch (...) {
    writer.join();
    throw;
  }
  writer.join();
  if (writer_error) std::rethrow_exception(writer_error);
  if (smoother) {
    backend::WriteLoopsCsv(out.Open("loops.csv"), smoother->closure_reports(), dr.rows);
    backend::WriteLoopConstraintsCsv(out.Open("loop_constraints.csv"), smoother->loops(),
                                     dr.rows);
  } else {
    WriteClosuresCsv(out.Open("loops.csv"), closures, dr.rows);
  }
  if (smoother && backend_options.compute_covariance && !smoother->covariances().empty()) {
    out.Write("covariance_smoothed.csv", CovarianceCsv(filtered.times, smoother->covariances()));
  }
  WriteTerrainCsv(out.Open("terrain_map.csv"), lineage.terrain);
  if (options.input.origin) {
    WriteRunGeoFiles(&out, *options.input.origin, columns, lineage.terrain,
                     options.frontend.cell_size_m);
  }
  out.Write("config_effective.yaml", config.EffectiveYaml());
  if (ins_result) {  // what Wheel-INS made of the raw IMU
    ins::WriteNavigationCsv(out.Open("ins_navigation.csv"), ins_result->navigation);
    out.Write("ins_dr.bin", common::EncodeDrBinary(dr.rows));
  }
  const double seconds_write = Since(t_write);

  const frontend::FilterStats& stats = filter.stats();
  nlohmann::json summary;
  summary["version"] = Version();
  summary["config"] = YamlToJson(config.Effective());
  summary["input"] = {{"path", ins_result ? args.imu_path : options.input.path},
                      {"rows_in_file", dr.rows.size()},
                      {"rows_processed", num_rows}};
  summary["seed"] = options.frontend.seed;
  summary["counts"] = {{"rows", num_rows},
                       {"particles", options.frontend.particles},
                       {"resamplings", stats.resamplings},
                       {"evaluations", stats.evaluations},
                       {"accepted_closures", stats.accepted},
                       {"best_lineage_closures", closures.size()},
                       {"loop_constraints", 0},
                       {"loop_constraints_rejected", 0},
                       {"optimizations", 0}};
  nlohmann::json warnings = nlohmann::json::array();
  if (stats.degenerate_weight_rows > 0) {
    warnings.push_back(std::to_string(stats.degenerate_weight_rows) +
                       " rows with weights summing to zero or overflowing");
  }
  if (smoother) AddBackendSummary(*smoother, &summary, &warnings);
  summary["warnings"] = warnings;
  summary["final_neff"] = filter.Neff();
  summary["best_particle"] = {{"index", best},
                              {"weight", filter.Weight(best)},
                              {"closures", filter.ClosureCount(best)}};
  summary["timings_s"] = {{"read_input", seconds_read},
                          {"frontend", seconds_filter},
                          {"frontend_particles", stats.seconds_particles},
                          {"frontend_resampling", stats.seconds_resampling},
                          {"frontend_output", stats.seconds_output},
                          {"backend", seconds_backend},
                          {"write_outputs", seconds_write},
                          {"total", Since(t_start)}};
  // Paths need not be UTF-8 (Linux); JSON must be: invalid bytes become U+FFFD there.
  out.Write("summary.json",
            summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  out.Commit();
  if (!args.quiet) {
    std::fprintf(stderr,
                 "wheelslam run: %d rows, %d particles: %lld closures accepted (%zu in the best "
                 "lineage), %d resamplings, final Neff %.1f%s, %.3f s; outputs in %s\n",
                 num_rows, options.frontend.particles, stats.accepted, closures.size(),
                 stats.resamplings, filter.Neff(),
                 smoother ? Format(", %d back-end solves", static_cast<int>(smoother->solves().size())).c_str() : "",
                 Since(t_start), output_dir.c_str());
  }
  return 0;
}

const CommandRegistrar kRegisterRun{Command{
    "run",
    "Run Wheel-SLAM on a DR file and write trajectories, closures and the terrain map",
    [](CLI::App* sub) -> std::function<int()> {
      auto args = std::make_shared<RunArguments>();
      sub->add_option("--config", args->config_path, "YAML config file (see config/)")
          ->required();
      CLI::Option* input =
          sub->add_option("--input", args->input_path, "DR file (overrides input.path)");
      CLI::Option* imu = sub->add_option(
          "--imu", args->imu_path,
          "raw wheel-IMU FILE instead of a DR file: Wheel-INS (wheelslam ins) makes the DR rows; "
          "also writes ins_navigation.csv and ins_dr.bin");
      imu->excludes(input);
      sub->add_option("--ins-config", args->ins_config_path,
                      "config FILE with the ins: keys for --imu (default: the --config file's "
                      "ins: section)")
          ->needs(imu);
      sub->add_option("--output", args->output_dir,
                      "output folder (default runs/<config name>)");
      sub->add_option("--seed", args->seed, "shorthand for --set frontend.seed=N");
      sub->add_option("--particles", args->particles,
                      "shorthand for --set frontend.particles=N");
      sub->add_option("--columns", args->columns,
                      "a text DR file's column names in order, e.g. time,distance,dphi,roll "
                      "(shorthand for --set input.columns=LIST; default: its header line)");
      sub->add_option("--set", args->overrides, "override a config key: KEY=VALUE (repeatable)")
          ->take_all();
      sub->add_flag("--trace", args->trace, "also write loop_evaluations.csv");
      sub->add_flag("--quiet", args->quiet, "no progress on stderr");
      return [args] { return Run(*args); };
    },
    10}};

}  // namespace
}  // namespace wheelslam::apps
