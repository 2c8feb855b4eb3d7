// input.* and frontend.* of the config to PipelineOptions, and the whole run's options.
#include <algorithm>
#include <cmath>

#include "common/geo_options.h"
#include "common/angles.h"
#include "common/error.h"
#include "common/memory.h"
#include "common/trajectory_io.h"
#include "pipeline/pipeline_options.h"

namespace wheelslam::pipeline {

using common::DegToRad;

namespace {

// Degrees for display and defaults: 0.05, not 0.049999999999999996 after the round trip.
double DefaultDeg(double rad) { return std::round(common::RadToDeg(rad) * 1e9) / 1e9; }

}  // namespace

void ReadFrontendKeys(common::Config& config, PipelineOptions* options) {
  PipelineOptions& o = *options;
  const frontend::FrontendOptions d;  // reference defaults

  o.input.path = config.GetPath("input.path", "");
  o.input.data_fraction = config.GetDouble("input.data_fraction", 1.0);
  if (!(o.input.data_fraction > 0.0 && o.input.data_fraction <= 1.0)) {
    config.Fail("input.data_fraction", "must be in (0, 1], got " + std::to_string(o.input.data_fraction));
  }
  o.input.max_rows = config.GetInt("input.max_rows", 0);
  if (o.input.max_rows < 0) {
    config.Fail("input.max_rows", "must be >= 0 (0: no limit), got " + std::to_string(o.input.max_rows));
  }
  const std::string columns = config.GetString("input.columns", "");
  if (!columns.empty()) {
    o.input.dr.columns = common::ParseDrColumnList(columns, config.source() + ": key input.columns");
  }
  const std::string spacing = config.GetString("input.spacing", "check");
  if (spacing == "check") {
    o.input.dr.spacing = common::DrSpacing::kCheck;
  } else if (spacing == "resample") {
    o.input.dr.spacing = common::DrSpacing::kResample;
  } else {
    config.Fail("input.spacing", "expected 'check' (rows must be 0.5 m apart) or 'resample', got '" +
                                     spacing + "'");
  }
  o.input.origin = common::ReadGeoOrigin(config, "input.origin");
  const std::optional<std::string> heading = config.GetScalar("input.initial_heading_deg");
  o.frontend.initial_heading = 0.0;
  if (heading && *heading == "file") {
    o.input.heading_from_file = true;
    config.RecordEffective("input.initial_heading_deg", YAML::Node("file"));
  } else {
    double deg = 0.0;
    if (heading) {
      try {
        size_t used = 0;
        deg = std::stod(*heading, &used);
        if (used != heading->size()) throw std::invalid_argument(*heading);
      } catch (const std::exception&) {
        config.Fail("input.initial_heading_deg", "expected a number of degrees or 'file', got '" +
                                                     *heading + "'");
      }
      if (!std::isfinite(deg)) config.Fail("input.initial_heading_deg", "must be finite");
    }
    config.RecordEffective("input.initial_heading_deg", YAML::Node(deg));
    o.frontend.initial_heading = DegToRad(deg);
  }

  frontend::FrontendOptions& f = o.frontend;
  const int seed = config.GetInt("frontend.seed", static_cast<int>(d.seed));
  if (seed < 0) config.Fail("frontend.seed", "must be >= 0, got " + std::to_string(seed));
  f.seed = static_cast<uint64_t>(seed);
  f.particles = config.GetInt("frontend.particles", d.particles);
  f.threads = config.GetInt("frontend.threads", d.threads);
  f.resample_neff_ratio = config.GetDouble("frontend.resample_neff_ratio", d.resample_neff_ratio);
  f.reset_weights_after_resampling =
      config.GetBool("frontend.reset_weights_after_resampling", d.reset_weights_after_resampling);
  const std::string update = config.GetString("frontend.weight_update", "reference");
  if (update == "reference") {
    f.weight_update = frontend::WeightUpdate::kReference;
  } else if (update == "paper") {
    f.weight_update = frontend::WeightUpdate::kPaper;
  } else {
    config.Fail("frontend.weight_update", "expected 'reference' or 'paper', got '" + update + "'");
  }
  f.motion.distance_std_ratio =
      config.GetDouble("frontend.motion.distance_std_ratio", d.motion.distance_std_ratio);
  f.motion.heading_increment_std = DegToRad(config.GetDouble(
      "frontend.motion.heading_increment_std_deg", DefaultDeg(d.motion.heading_increment_std)));
  f.cell_size_m = config.GetDouble("frontend.map.cell_size_m", d.cell_size_m);
  f.loop.sequence_length = config.GetInt("frontend.loop.sequence_length", d.loop.sequence_length);
  f.loop.window = config.GetInt("frontend.loop.window", d.loop.window);
  f.loop.correlation_threshold =
      config.GetDouble("frontend.loop.correlation_threshold", d.loop.correlation_threshold);
  f.loop.min_count_above = config.GetInt("frontend.loop.min_count_above", d.loop.min_count_above);
  f.loop.revisit_min_interval_s =
      config.GetDouble("frontend.loop.revisit_min_interval_s", d.loop.revisit_min_interval_s);
  f.loop.max_heading_difference = DegToRad(config.GetDouble(
      "frontend.loop.max_heading_difference_deg", DefaultDeg(d.loop.max_heading_difference)));
  o.replay_normals = config.GetPath("frontend.random.replay_normals", "");
  o.replay_uniforms = config.GetPath("frontend.random.replay_uniforms", "");
  if (o.replay_normals.empty() != o.replay_uniforms.empty()) {
    config.Fail(o.replay_normals.empty() ? "frontend.random.replay_normals"
                                         : "frontend.random.replay_uniforms",
                "the replay draws need both files (replay_normals and replay_uniforms) or neither");
  }
  try {
    f.Validate();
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
