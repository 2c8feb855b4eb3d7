// `wheelslam run`: the pipeline (pipeline/pipeline.h: the front-end and, when enabled, the
// pose-graph back-end) on a DR file, or on raw wheel-IMU data through Wheel-INS first (--imu),
// writing the output folder of interfaces.md. Owns the arguments, the config, the output folder,
// summary.json and the console: progress on stderr.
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

#include "apps/build_info.h"
#include "apps/command.h"
#include "apps/ins_options.h"
#include "backend/smoother_io.h"
#include "common/angles.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/output_set.h"
#include "common/paths.h"
#include "common/trajectory_io.h"
#include "ins/dr_resampler.h"
#include "ins/imu_reader.h"
#include "ins/nav_io.h"
#include "ins/wheel_ins.h"
#include "pipeline/pipeline.h"
#include "pipeline/run_outputs.h"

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
  std::string export_graph;  ///< g2o file for the back-end's final pose graph
  bool trace = false;
  bool quiet = false;
};

/// Progress on stderr, throttled: a rewritten line on a terminal, 10 % steps otherwise. It
/// shows the back-end's share of the time so far and the time left at the rate so far (the
/// back-end's cost per re-solve does not grow with the drive, so the rate is steady).
class Progress {
 public:
  Progress(bool enabled, int total) : enabled_(enabled), total_(total), tty_(isatty(2) != 0) {}
  void Update(const pipeline::RunProgress& p) {
    if (!enabled_) return;
    const int done = p.done;
    const int percent = static_cast<int>(100.0 * done / total_);
    const auto now = Clock::now();
    if (tty_) {
      if (done != total_ && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      std::fprintf(stderr, "\rwheelslam run: %3d%% (row %d/%d)%s", percent, done, total_,
                   Details(p).c_str());
      if (done == total_) std::fprintf(stderr, "\n");
    } else if (percent >= next_percent_ || done == total_) {
      std::fprintf(stderr, "wheelslam run: %d%% (row %d/%d)%s\n", percent, done, total_,
                   Details(p).c_str());
      next_percent_ = percent / 10 * 10 + 10;
    }
  }

 private:
  static std::string Details(const pipeline::RunProgress& p) {
    const double spent = p.seconds_frontend + p.seconds_backend;
    if (!(spent > 0.0) || p.done <= 0) return "";
    const double share = 100.0 * p.seconds_backend / spent;
    if (p.done >= p.total) return common::Format(", back-end %.0f%% of %.1f s", share, spent);
    const double eta = spent / p.done * (p.total - p.done);
    return common::Format(", back-end %.0f%% of %.1f s, ETA %.0f s", share, spent, eta);
  }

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

// The back-end's counts, totals and per-solve arrays in summary.json.
void AddBackendSummary(const pipeline::PipelineResult& result, nlohmann::json* summary,
                       nlohmann::json* warnings) {
  const backend::SolveStatistics solve = backend::SummarizeSolves(result.solves);
  (*summary)["counts"]["loop_constraints"] = solve.num_loops;
  (*summary)["counts"]["loop_constraints_rejected"] = solve.num_rejected;
  (*summary)["counts"]["optimizations"] = solve.solves;
  nlohmann::json rows = nlohmann::json::array(), iterations = nlohmann::json::array(),
                 seconds = nlohmann::json::array();
  for (const backend::SolveReport& r : result.solves) {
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
  // The odometry's bias states (backend.odometry.heading_bias_* etc.; 0 where off).
  const backend::FinalGraph& graph = result.graph;
  double bias_rms = 0.0;
  // The Gauss-Markov part about the constant bias.
  for (double b : graph.heading_bias_rad_per_m) {
    bias_rms += (b - graph.heading_drift_rad_per_m) * (b - graph.heading_drift_rad_per_m);
  }
  if (!graph.heading_bias_rad_per_m.empty()) {
    bias_rms = std::sqrt(bias_rms / static_cast<double>(graph.heading_bias_rad_per_m.size()));
  }
  (*summary)["backend"]["heading_drift_deg_per_100m"] =
      common::RadToDeg(graph.heading_drift_rad_per_m) * 100.0;
  (*summary)["backend"]["heading_bias_rms_deg_per_100m"] = common::RadToDeg(bias_rms) * 100.0;
  (*summary)["backend"]["distance_scale_error"] = graph.distance_scale_error;
  if (graph.batch_check_max_m >= 0.0) {
    (*summary)["backend"]["batch_check_max_m"] = graph.batch_check_max_m;
    (*summary)["backend"]["batch_check_row"] = graph.batch_check_row;
    (*summary)["backend"]["batch_check_output_cost"] = graph.batch_check_output_cost;
    (*summary)["backend"]["batch_check_cost"] = graph.batch_check_cost;
  }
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
  pipeline::PipelineOptions options = pipeline::ReadPipelineOptions(config);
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
  std::unique_ptr<common::OutputFile> graph_file;
  if (!args.export_graph.empty()) {
    if (!options.backend.enabled) {
      throw common::ConfigError("--export-graph: the back-end is disabled (backend.enabled: false)");
    }
    graph_file = std::make_unique<common::OutputFile>(args.export_graph, "--export-graph");
  }

  // Memory, before the work (a binary file's rows are known from its size), and again after.
  {
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(options.input.path, ec);
    if (!ins_options && !ec && !common::IsTextDrFile(options.input.path)) {
      pipeline::CheckRunMemory(options, static_cast<double>(bytes / 32), config.source());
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
  pipeline::CheckRunMemory(options, static_cast<double>(dr.rows.size()), config.source());
  const double seconds_read = Since(t_read);

  std::ostream* trace = nullptr;
  if (args.trace) {
    trace = &out.Open("loop_evaluations.csv");
    *trace << "row,particle,revisit_row,corr,window_fill,n_above,accepted,weight\n";
  }
  std::function<void(const frontend::LoopEvaluation&)> observer;
  if (trace != nullptr) {
    observer = [trace](const frontend::LoopEvaluation& e) {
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
    };
  }
  const int num_rows = pipeline::RowsToProcess(options.input, dr.rows.size());
  Progress progress(!args.quiet, std::max(num_rows, 1));
  const pipeline::PipelineResult result = pipeline::RunPipeline(
      options, dr, [&progress](const pipeline::RunProgress& p) { progress.Update(p); }, observer);

  // Results.
  const auto t_write = Clock::now();
  pipeline::WriteRunOutputs(result, dr.rows, &out);
  if (options.input.origin) {
    pipeline::WriteGeoOutputs(result, *options.input.origin, options.frontend.cell_size_m, &out);
  }
  out.Write("config_effective.yaml", config.EffectiveYaml());
  if (ins_result) {  // what Wheel-INS made of the raw IMU
    ins::WriteNavigationCsv(out.Open("ins_navigation.csv"), ins_result->navigation,
                            ins_options->mounting.wheel_radius_scale_std > 0.0);
    out.Write("ins_dr.bin", common::EncodeDrBinary(dr.rows));
  }
  const double seconds_write = Since(t_write);

  const frontend::FilterStats& stats = result.stats;
  nlohmann::json summary;
  summary["version"] = Version();
  summary["provenance"] = Provenance(ins_result ? args.imu_path : options.input.path);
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
                       {"best_lineage_closures", result.closures.size()},
                       {"loop_constraints", 0},
                       {"loop_constraints_rejected", 0},
                       {"optimizations", 0}};
  nlohmann::json warnings = nlohmann::json::array();
  if (stats.degenerate_weight_rows > 0) {
    warnings.push_back(std::to_string(stats.degenerate_weight_rows) +
                       " rows with weights summing to zero or overflowing");
  }
  if (result.has_smoothed) AddBackendSummary(result, &summary, &warnings);
  summary["warnings"] = warnings;
  summary["final_neff"] = result.final_neff;
  summary["best_particle"] = {{"index", result.best_particle},
                              {"weight", result.best_weight},
                              {"closures", result.best_particle_closures}};
  summary["timings_s"] = {{"read_input", seconds_read},
                          {"frontend", result.seconds_frontend},
                          {"frontend_particles", stats.seconds_particles},
                          {"frontend_resampling", stats.seconds_resampling},
                          {"frontend_output", stats.seconds_output},
                          {"backend", result.seconds_backend},
                          {"write_outputs", seconds_write},
                          {"total", Since(t_start)}};
  // Paths need not be UTF-8 (Linux); JSON must be: invalid bytes become U+FFFD there.
  out.Write("summary.json",
            summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  if (graph_file) {  // renamed in place just before the folder is swapped in
    pipeline::WriteFinalGraph(graph_file->stream(), result);
    graph_file->Commit();
  }
  out.Commit();
  if (!args.quiet) {
    std::fprintf(stderr,
                 "wheelslam run: %d rows, %d particles: %lld closures accepted (%zu in the best "
                 "lineage), %d resamplings, final Neff %.1f%s, %.3f s; outputs in %s\n",
                 num_rows, options.frontend.particles, stats.accepted, result.closures.size(),
                 stats.resamplings, result.final_neff,
                 result.has_smoothed
                     ? Format(", %d back-end solves", static_cast<int>(result.solves.size())).c_str()
                     : "",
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
      sub->add_option("--export-graph", args->export_graph,
                      "also write the back-end's final pose graph to this g2o FILE (rejected and "
                      "down-weighted loops marked by comment lines; wheelslam posegraph reads it)");
      sub->add_flag("--quiet", args->quiet, "no progress on stderr");
      return [args] { return Run(*args); };
    },
    10}};

}  // namespace
}  // namespace wheelslam::apps
