// input.* and frontend.* of the config to PipelineOptions, and the whole run's options.
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "common/geo_options.h"
#include "common/memory.h"
#include "common/option_table.h"
#include "common/trajectory_io.h"
#include "pipeline/pipeline_options.h"

namespace wheelslam::pipeline {
namespace {

using common::Choice;
using common::Range;
#define MEMBER(m) WHEELSLAM_MEMBER(PipelineOptions, m)

// input.* and frontend.*, in reading order (the order of config_effective.yaml). The ranges are
// the front-end's (frontend::FrontendOptions::Validate checks them again for library callers, and
// a test checks that both agree); the replay pair and min_count_above < window are checked by hand
// below and in Validate.
// input.initial_pose: a section of five numbers, each optional.
void ReadInitialPose(common::Config& config, PipelineOptions& o) {
  const std::string prefix = "input.initial_pose";
  if (!config.Has(prefix)) return;
  if (config.SectionKeys(prefix).empty()) {
    config.Fail(prefix, "expected a section of north_m, east_m, north_std_m, east_std_m, "
                        "heading_std_deg");
  }
  frontend::StartOptions& s = o.frontend.start;
  const auto read = [&](const char* key, bool std, double scale) {
    const std::string full = prefix + "." + key;
    const double v = config.GetDouble(full, 0.0);
    if (!std::isfinite(v) || (std && v < 0.0)) {
      config.Fail(full, common::Format("%g must be %s", v, std ? ">= 0" : "finite"));
    }
    return v * scale;
  };
  s.north_m = read("north_m", false, 1.0);
  s.east_m = read("east_m", false, 1.0);
  s.north_std_m = read("north_std_m", true, 1.0);
  s.east_std_m = read("east_std_m", true, 1.0);
  s.heading_std = read("heading_std_deg", true, common::DegToRad(1.0));
}

common::OptionTable<PipelineOptions> MakeFrontendTable() {
  common::OptionTable<PipelineOptions> t(common::KeyEqualsValueMessage);
  const common::Unit deg = common::kDegrees;
  t.Path("input.path", MEMBER(input.path),
         "DR file (relative to the config file); `--input` overrides");
  t.Real("input.data_fraction", MEMBER(input.data_fraction), common::kAsTyped, Range("(0, 1]"),
         "process the first floor(M x fraction) rows (`seq1.yaml`: 0.5)");
  t.Integer("input.max_rows", MEMBER(input.max_rows), Range(">= 0", "0: no limit"),
            "then at most this many rows", "rows");
  t.Custom(
      "input.columns",
      [](common::Config& config, PipelineOptions& o) {
        const std::string columns = config.GetString("input.columns", "");
        if (!columns.empty()) {
          o.input.dr.columns =
              common::ParseDrColumnList(columns, config.source() + ": key input.columns");
        }
      },
      "\"\"", "", "column names",
      "a text DR file's column names in file order (`--columns`), e.g. time,distance,dphi,roll; "
      "\"\": its header line");
  t.Names<common::DrSpacing>(
      "input.spacing", MEMBER(input.dr.spacing),
      {{"check", static_cast<int>(common::DrSpacing::kCheck), "rows must be 0.5 m apart"},
       {"resample", static_cast<int>(common::DrSpacing::kResample)}},
      "`check`: rows must be 0.5 m of travel apart; `resample`: resample them to 0.5 m");
  t.Section(
      "input.origin",
      [](common::Config& config, PipelineOptions& o) {
        o.input.origin = common::ReadGeoOrigin(config, "input.origin");
      },
      "deg, m",
      "`latitude_deg`, `longitude_deg`, `height_m`, `heading_deg`: geo anchor of the local frame "
      "(KML / GeoJSON outputs)");
  t.NumberOrWord("input.initial_heading_deg", MEMBER(frontend.initial_heading), deg, "file",
                 MEMBER(input.heading_from_file), Range(),
                 "initial heading (from north towards east), or `file`: row 0's heading column "
                 "(`default.yaml`: `file`, `seq1.yaml`: 27.58)");
  t.Section("input.initial_pose", ReadInitialPose, "m, deg",
            "`north_m`, `east_m`: the drive's start in the map's frame (0, 0); `north_std_m`, "
            "`east_std_m`, `heading_std_deg`: how well it is known, each particle drawing its "
            "own start about it (0); the heading is input.initial_heading_deg");
  t.Custom(
      "input.prior_maps",
      [](common::Config& config, PipelineOptions& o) {
        o.input.prior_maps = config.GetPathList("input.prior_maps");
      },
      "[]", "", "folders",
      "earlier runs' output folders (relative to the config file; `--prior-map`): their "
      "terrain along their smoothed trajectories is every particle's map from the start");
  t.Bool("input.joint_prior_maps", MEMBER(input.joint_prior_maps),
         "with input.prior_maps and the back-end (`--joint`): the final solve frees the maps' "
         "drives too, each with its own odometry and closures, and the run writes the new map to "
         "joint_map/1, 2, ...; false: the maps are held as the reference");
  t.Integer<uint64_t>("frontend.seed", MEMBER(frontend.seed), Range(">= 0"),
                      "seed of the filter's draws (the simulator has its own)");
  t.Integer("frontend.particles", MEMBER(frontend.particles), Range("[1, 10000000]"),
            "particles N");
  t.Integer("frontend.threads", MEMBER(frontend.threads), Range("[0, 4]", "0: one per core"),
            "threads for the particle loop (at most 4); results do not depend on it");
  t.Real("frontend.resample_neff_ratio", MEMBER(frontend.resample_neff_ratio), common::kAsTyped,
         Range("[0, 1]"), "resample when Neff < ratio x N (Algorithm 1 says 0.75)");
  t.Bool("frontend.reset_weights_after_resampling", MEMBER(frontend.reset_weights_after_resampling),
         "true: weights 1/N after resampling (the reference keeps the parents' unnormalised ones)");
  t.Names<frontend::WeightUpdate>(
      "frontend.weight_update", MEMBER(frontend.weight_update),
      {{"reference", static_cast<int>(frontend::WeightUpdate::kReference)},
       {"paper", static_cast<int>(frontend::WeightUpdate::kPaper)}},
      "`reference`: w x= exp(rms(V) n_above / W); `paper`: eq. (7), w x= (n_above / W) "
      "exp(rms(V))");
  t.Real("frontend.motion.distance_std_ratio", MEMBER(frontend.motion.distance_std_ratio),
         common::kAsTyped, Range("[0, 1)"),
         "distance noise std as a fraction of the step (0.025 m on 0.5 m)");
  t.Real("frontend.motion.heading_increment_std_deg", MEMBER(frontend.motion.heading_increment_std),
         deg, Range("[0, 180)"), "heading-increment noise std per row");
  t.Real("frontend.map.cell_size_m", MEMBER(frontend.cell_size_m), common::Plain("m"), Range("> 0"),
         "grid cell size g");
  t.Integer("frontend.loop.sequence_length", MEMBER(frontend.loop.sequence_length), Range(">= 2"),
            "roll samples compared per correlation (50 m; the paper's table says 25 m)", "rows");
  t.Integer("frontend.loop.window", MEMBER(frontend.loop.window), Range("[1, 10000]"),
            "correlation window W (N_r)", "evaluations");
  t.Real("frontend.loop.correlation_threshold", MEMBER(frontend.loop.correlation_threshold),
         common::kAsTyped, Range("[-1, 1)"), "C_thr, Pearson correlation");
  t.Integer("frontend.loop.min_count_above", MEMBER(frontend.loop.min_count_above),
            Range::CheckedByHand("[0, window)"),
            "accepted when more than this many window values exceed C_thr");
  t.Real("frontend.loop.revisit_min_interval_s", MEMBER(frontend.loop.revisit_min_interval_s),
         common::Plain("s"), Range(">= 0"),
         "a cell is a revisit candidate only this long after its last visit");
  t.Real("frontend.loop.max_heading_difference_deg", MEMBER(frontend.loop.max_heading_difference),
         deg, Range("(0, 180]"), "heading gate against the cell's entry heading");
  t.Path("frontend.random.replay_normals", MEMBER(replay_normals),
         "the reference's normal draws from a file, for exact comparisons (with replay_uniforms)");
  t.Path("frontend.random.replay_uniforms", MEMBER(replay_uniforms),
         "the reference's uniform draws from a file (with replay_normals)");
  return t;
}

#undef MEMBER

}  // namespace

const common::OptionTable<PipelineOptions>& FrontendKeys() {
  static const common::OptionTable<PipelineOptions> table = MakeFrontendTable();
  return table;
}

void ReadFrontendKeys(common::Config& config, PipelineOptions* options) {
  FrontendKeys().Read(config, options);
  PipelineOptions& o = *options;
  if (o.replay_normals.empty() != o.replay_uniforms.empty()) {
    config.Fail(o.replay_normals.empty() ? "frontend.random.replay_normals"
                                         : "frontend.random.replay_uniforms",
                "the replay draws need both files (replay_normals and replay_uniforms) or neither");
  }
  try {
    o.frontend.Validate();
  } catch (const common::ConfigError& e) {
    throw common::ConfigError(config.source() + ": " + e.what());
  }
}

PipelineOptions ReadPipelineOptions(common::Config& config) {
  PipelineOptions options;
  ReadFrontendKeys(config, &options);
  options.backend = ReadBackendOptions(config);
  return options;
}

PipelineOptions LoadPipelineOptions(const std::string& config_path,
                                    const std::vector<std::string>& overrides,
                                    common::Config* effective) {
  common::Config config = common::Config::FromFile(config_path);
  for (const std::string& assignment : overrides) config.Override(assignment);
  PipelineOptions options = ReadPipelineOptions(config);
  config.CheckAllKeysUsed();
  if (effective != nullptr) *effective = std::move(config);
  return options;
}

int RowsToProcess(const InputOptions& input, size_t rows_in_file) {
  double rows = std::floor(static_cast<double>(rows_in_file) * input.data_fraction);
  if (input.max_rows > 0) rows = std::min(rows, static_cast<double>(input.max_rows));
  return static_cast<int>(rows);
}

void CheckRunMemory(const PipelineOptions& options, double rows_in_file,
                    const std::string& config_source) {
  double rows = std::floor(rows_in_file * options.input.data_fraction);
  if (options.input.max_rows > 0) rows = std::min(rows, static_cast<double>(options.input.max_rows));
  const double particles = options.frontend.particles;
  const double estimate = 32.0 * rows_in_file + 400.0 * rows + 16.0 * particles * rows +
                          particles * (256.0 + 16.0 * options.frontend.loop.window);
  common::CheckMemory(estimate, config_source + ": key frontend.particles",
                      common::Format("%d particles x %.0f rows (input.max_rows, input.data_fraction)",
                                     options.frontend.particles, rows));
}

}  // namespace wheelslam::pipeline
