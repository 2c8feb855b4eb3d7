// `wheelslam run`: the pipeline (pipeline/pipeline.h: the front-end and, when enabled, the
// pose-graph back-end) on a DR file, or on raw wheel-IMU data through Wheel-INS first (--imu),
// writing the output folder of interfaces.md. Owns the arguments, the config, the output folder,
// summary.json (run_summary.h), solves.csv and the console: progress on stderr.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/command.h"
#include "apps/ins_input.h"
#include "apps/ins_options.h"
#include "apps/run_summary.h"
#include "backend/smoother_io.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/output_set.h"
#include "common/paths.h"
#include "common/trajectory_io.h"
#include "ins/nav_io.h"
#include "ins/wheel_ins.h"
#include "pipeline/pipeline.h"
#include "pipeline/run_outputs.h"

namespace wheelslam::apps {
namespace {

using common::Format;
using Clock = std::chrono::steady_clock;
constexpr double kTraceWarningMb = 100.0;  ///< --trace warns above this bound of its file [MB]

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
  std::vector<std::string> prior_maps;  ///< --prior-map: input.prior_maps
  bool joint = false;                   ///< --joint: input.joint_prior_maps
  std::string export_graph;  ///< g2o file for the back-end's final pose graph
  bool trace = false;
  bool quiet = false;
};

/// Progress on stderr, throttled: a rewritten line on a terminal, 10 % steps otherwise. The
/// time left is the rows left at the recent rate (rows per wall-clock second over the last
/// quarter of the time so far, at least 1 s): a row costs more later in a drive (more revisits,
/// more closures for the back-end), so the average since the start promised too little. No
/// estimate before 1 s or 2 % of the rows; the back-end's share only once it has run.
class Progress {
 public:
  Progress(bool enabled, int total)
      : enabled_(enabled), total_(total), tty_(isatty(2) != 0), start_(Clock::now()) {}
  void Update(const pipeline::RunProgress& p) {
    if (!enabled_) return;
    const int done = p.done;
    const int percent = static_cast<int>(100.0 * done / total_);
    const auto now = Clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (samples_.empty() || elapsed - samples_.back().seconds >= 0.05 || done == total_) {
      samples_.push_back({elapsed, done});
    }
    if (tty_) {
      if (done != total_ && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      std::fprintf(stderr, "\rwheelslam run: %3d%% (row %d/%d)%s\033[K", percent, done, total_,
                   Details(p, elapsed).c_str());
      if (done == total_) std::fprintf(stderr, "\n");
    } else if (percent >= next_percent_ || done == total_) {
      std::fprintf(stderr, "wheelslam run: %d%% (row %d/%d)%s\n", percent, done, total_,
                   Details(p, elapsed).c_str());
      next_percent_ = percent / 10 * 10 + 10;
    }
  }

 private:
  struct Sample {
    double seconds;
    int done;
  };

  // Rows per second over the recent window, from the samples (older ones are dropped).
  double RecentRate(double elapsed) {
    const double window = std::max(1.0, 0.25 * elapsed);
    while (samples_.size() > 2 && samples_[1].seconds <= elapsed - window) samples_.pop_front();
    const Sample& first = samples_.front();
    const Sample& last = samples_.back();
    return last.seconds > first.seconds ? (last.done - first.done) / (last.seconds - first.seconds)
                                        : 0.0;
  }

  std::string Details(const pipeline::RunProgress& p, double elapsed) {
    std::string out;
    if (p.seconds_backend >= 0.05) {  // below, "0.0 s" says nothing
      out += common::Format(", back-end %.1f s of %.1f s", p.seconds_backend,
                            p.seconds_frontend + p.seconds_backend);
    }
    const double rate = RecentRate(elapsed);
    if (p.done < p.total && elapsed >= 1.0 && p.done >= 0.02 * p.total && rate > 0.0) {
      const double eta = (p.total - p.done) / rate;
      out += eta < 10.0 ? common::Format(", about %.1f s left", eta)
                        : common::Format(", about %.0f s left", eta);
    }
    return out;
  }

  bool enabled_;
  int total_;
  bool tty_;
  Clock::time_point start_;
  int next_percent_ = 10;
  Clock::time_point last_{};
  std::deque<Sample> samples_;
};

// The run's settings: the config (the file, then --set in order, then the shorthands), the
// pipeline's options and, with --imu, Wheel-INS's; every key used, every input file present.
struct RunSetup {
  common::Config config;
  pipeline::PipelineOptions options;
  std::optional<ins::InsOptions> ins;  ///< with --imu
};

RunSetup LoadRunSetup(const RunArguments& args) {
  // Without --config every key has its default (config/default.yaml's values but
  // input.initial_heading_deg 0): --input or --set input.path=... names the rows.
  if (!args.config_path.empty()) common::CheckInputPath(args.config_path, "--config");
  if (args.input_path) common::CheckInputPath(*args.input_path, "--input");
  RunSetup setup{args.config_path.empty() ? common::Config("<defaults>")
                                          : common::Config::FromFile(args.config_path),
                 {}, {}};
  common::Config& config = setup.config;
  for (const std::string& assignment : args.overrides) config.Override(assignment);
  if (args.particles) config.Override("frontend.particles=" + std::to_string(*args.particles));
  if (args.seed) config.Override("frontend.seed=" + std::to_string(*args.seed));
  if (args.columns) config.Override("input.columns=" + *args.columns);
  if (args.joint) config.Override("input.joint_prior_maps=true");
  pipeline::PipelineOptions& options = setup.options;
  options = pipeline::ReadPipelineOptions(config);
  if (!args.imu_path.empty()) {
    if (args.ins_config_path.empty()) {
      setup.ins = ReadInsOptions(&config);
    } else {
      common::Config ins_config = common::Config::FromFile(args.ins_config_path);
      setup.ins = ReadInsOptions(&ins_config);
      ins_config.CheckAllKeysUsed();
    }
  }
  config.CheckAllKeysUsed();
  if (args.input_path) {
    options.input.path = std::filesystem::absolute(*args.input_path).lexically_normal().string();
    config.RecordEffective("input.path", YAML::Node(options.input.path));
  }
  if (!args.prior_maps.empty()) {
    options.input.prior_maps.clear();
    YAML::Node folders(YAML::NodeType::Sequence);
    folders.SetStyle(YAML::EmitterStyle::Flow);
    for (const std::string& folder : args.prior_maps) {
      options.input.prior_maps.push_back(
          std::filesystem::absolute(folder).lexically_normal().string());
      folders.push_back(options.input.prior_maps.back());
    }
    config.RecordEffective("input.prior_maps", folders);
  }
  if (options.input.path.empty() && !setup.ins) {
    throw common::ConfigError(config.source() + ": key input.path: no DR file (set it or use --input)");
  }
  if (setup.ins) {
    CheckInsInputPaths(args.imu_path, "--imu", *setup.ins);
  } else {
    common::CheckInputPath(options.input.path, "input.path");
  }
  if (!options.replay_normals.empty()) {
    common::CheckInputPath(options.replay_normals, "frontend.random.replay_normals");
    common::CheckInputPath(options.replay_uniforms, "frontend.random.replay_uniforms");
  }
  return setup;
}

// --export-graph's file, checked before any work (nullptr without the option).
std::unique_ptr<common::OutputFile> OpenGraphFile(const RunArguments& args,
                                                  const RunSetup& setup) {
  if (args.export_graph.empty()) return nullptr;
  if (!setup.options.backend.enabled) {
    throw common::ConfigError("--export-graph: the back-end is disabled (backend.enabled: false)");
  }
  return std::make_unique<common::OutputFile>(args.export_graph, "--export-graph");
}

// The memory a binary DR file's rows need, known from its size before reading it.
void CheckMemoryBeforeReading(const RunSetup& setup) {
  const std::string& path = setup.options.input.path;
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (!setup.ins && !ec && !common::IsTextDrFile(path)) {
    pipeline::CheckRunMemory(setup.options, static_cast<double>(bytes / 32), setup.config.source());
  }
}

// The DR rows the pipeline runs on: the DR file's, or Wheel-INS's from the raw IMU (--imu).
struct RunInput {
  common::DrSequence dr;
  std::optional<ins::InsResult> ins;  ///< what Wheel-INS made of the raw IMU
  std::string path;                   ///< the file read
  double seconds = 0.0;
};

RunInput ReadRunInput(const RunArguments& args, const RunSetup& setup) {
  const auto t_read = Clock::now();
  RunInput input;
  if (setup.ins) {  // Wheel-INS first: raw IMU -> navigation -> DR rows
    const std::string& ins_source =
        args.ins_config_path.empty() ? setup.config.source() : args.ins_config_path;
    InsOnFile run = RunInsOnFile(args.imu_path, "--imu", *setup.ins, ins_source);
    input.ins = std::move(run.result);
    input.dr.source = args.imu_path;
    input.dr.rows = std::move(run.rows);
    input.path = args.imu_path;
  } else {
    input.dr = common::ReadDrFile(setup.options.input.path, setup.options.input.dr);
    input.path = setup.options.input.path;
  }
  pipeline::CheckRunMemory(setup.options, static_cast<double>(input.dr.rows.size()),
                           setup.config.source());
  input.seconds = Since(t_read);
  return input;
}

// --trace: every loop evaluation of the filter as a line of loop_evaluations.csv.
std::function<void(const frontend::LoopEvaluation&)> TraceObserver(common::OutputSet* out) {
  std::ostream* trace = &out->Open("loop_evaluations.csv");
  *trace << "row,particle,revisit_row,corr,window_fill,n_above,accepted,weight\n";
  return [trace](const frontend::LoopEvaluation& e) {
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

// The result files (pipeline/run_outputs.h), the effective config, Wheel-INS's files with --imu
// and, when the back-end ran, solves.csv; returns the seconds spent.
double WriteOutputs(const RunSetup& setup, const RunInput& input,
                    const pipeline::PipelineResult& result, common::OutputSet* out) {
  const auto t_write = Clock::now();
  if (result.joint_left_out > 0) {
    std::fprintf(stderr,
                 "wheelslam run: warning: %d closures of the prior maps against their own maps "
                 "left out of the joint solve: give those maps before them (summary.json "
                 "joint_map)\n",
                 result.joint_left_out);
  }
  pipeline::WriteRunOutputs(result, input.dr.rows, out);
  if (result.geo_origin) {
    pipeline::WriteGeoOutputs(result, *result.geo_origin, setup.options.frontend.cell_size_m, out);
  }
  out->Write("config_effective.yaml", setup.config.EffectiveYaml());
  if (input.ins) {  // what Wheel-INS made of the raw IMU
    ins::WriteNavigationCsv(out->Open("ins_navigation.csv"), input.ins->navigation,
                            setup.ins->mounting.wheel_radius_scale_std > 0.0);
    out->Write("ins_dr.bin", common::EncodeDrBinary(input.dr.rows));
  }
  if (result.has_smoothed) backend::WriteSolvesCsv(out->Open("solves.csv"), result.solves);
  return Since(t_write);
}

// Before the work, on stderr: a resampled input (input.spacing: resample) and a --trace that may
// grow large. A trace line is about 60 bytes, at most one per particle and row.
void ReportInput(const RunInput& input, int num_rows, bool trace, int particles) {
  if (input.dr.resampled()) {
    std::fprintf(stderr,
                 "wheelslam run: input.spacing resample: %s: %zu rows resampled to %zu rows, one "
                 "every 0.5 m of travel (%d processed)\n",
                 common::Printable(input.path).c_str(), input.dr.rows_in_file,
                 input.dr.rows.size(), num_rows);
  }
  const double trace_bound_mb = 60.0 * particles * static_cast<double>(num_rows) / 1e6;
  if (trace && trace_bound_mb > kTraceWarningMb) {
    std::fprintf(stderr,
                 "wheelslam run: warning: --trace may write up to %.0f MB to "
                 "loop_evaluations.csv (%d particles x %d rows, one line of about 60 bytes per "
                 "correlation evaluation)\n",
                 trace_bound_mb, particles, num_rows);
  }
}

// The one line of a run's outcome on stderr.
void ReportRun(const RunSetup& setup, int num_rows, const pipeline::PipelineResult& result,
               double seconds, const std::string& output_dir) {
  std::fprintf(stderr,
               "wheelslam run: %d rows, %d particles: %lld closures accepted (%zu in the best "
               "lineage), %d resamplings, final Neff %.1f%s, %.3f s; outputs in %s\n",
               num_rows, setup.options.frontend.particles, result.stats.accepted,
               result.closures.size(), result.stats.resamplings, result.final_neff,
               result.has_smoothed
                   ? Format(", %d back-end solves", static_cast<int>(result.solves.size())).c_str()
                   : "",
               seconds, output_dir.c_str());
}

int Run(const RunArguments& args) {
  const auto t_start = Clock::now();
  // 1. The settings, and the outputs checked before any work: the output folder (with its hidden
  //    sibling) replaces the previous one as a whole at the end, or nothing changes.
  const RunSetup setup = LoadRunSetup(args);
  const std::string output_dir =
      args.output_dir ? *args.output_dir
      : args.config_path.empty()
          ? std::string("runs/run")
          : "runs/" + std::filesystem::path(args.config_path).stem().string();
  common::OutputSet out(output_dir, "run");
  const std::unique_ptr<common::OutputFile> graph_file = OpenGraphFile(args, setup);
  // 2. The input (memory checked before and after reading).
  CheckMemoryBeforeReading(setup);
  const RunInput input = ReadRunInput(args, setup);
  // 3. The pipeline, with progress on stderr.
  const int num_rows = pipeline::RowsToProcess(setup.options.input, input.dr.rows.size());
  if (!args.quiet) ReportInput(input, num_rows, args.trace, setup.options.frontend.particles);
  Progress progress(!args.quiet, std::max(num_rows, 1));
  const pipeline::PipelineResult result = pipeline::RunPipeline(
      setup.options, input.dr, [&progress](const pipeline::RunProgress& p) { progress.Update(p); },
      args.trace ? TraceObserver(&out) : nullptr);
  // 4. The result files.
  const double seconds_write = WriteOutputs(setup, input, result, &out);
  // 5. The summary. Paths need not be UTF-8 (Linux); JSON must be: invalid bytes become U+FFFD.
  const bool resampled = input.dr.resampled();
  const nlohmann::json summary = RunSummary(
      {&setup.config, &setup.options, input.path,
       resampled ? input.dr.rows_in_file : input.dr.rows.size(),
       resampled ? input.dr.rows.size() : 0, num_rows, &result, input.seconds, seconds_write,
       t_start});
  out.Write("summary.json",
            summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  // 6. Everything in place: --export-graph's file renamed just before the folder is swapped in.
  if (graph_file) {
    pipeline::WriteFinalGraph(graph_file->stream(), result);
    graph_file->Commit();
  }
  out.Commit();
  // 7. The report.
  if (!args.quiet) ReportRun(setup, num_rows, result, Since(t_start), output_dir);
  return 0;
}

const CommandRegistrar kRegisterRun{Command{
    "run",
    "Run Wheel-SLAM on a DR file and write trajectories, closures and the terrain map",
    [](CLI::App* sub) -> std::function<int()> {
      auto args = std::make_shared<RunArguments>();
      sub->add_option("--config", args->config_path,
                      "YAML config file (see config/; default: every key's default)");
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
                      "output folder (default runs/<config name>, runs/run without --config)");
      sub->add_option("--prior-map", args->prior_maps,
                      "an earlier run's output folder whose terrain map this drive starts in "
                      "(repeatable; replaces input.prior_maps; the start pose: input.initial_pose)");
      sub->add_flag("--joint", args->joint,
                    "smooth the prior maps' drives with this one (shorthand for --set "
                    "input.joint_prior_maps=true): the new map goes to OUTPUT/joint_map/1, 2, ...");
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
