// The options of a whole run (input.*, frontend.*, backend.*) and their mapping from the YAML
// config (interfaces.md): YAML is read here, never in frontend/ or backend/. Units convert once,
// at load (*_deg keys become radians).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "backend/smoother.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/geodetic.h"
#include "common/option_table.h"
#include "frontend/frontend_options.h"

namespace wheelslam::pipeline {

/// input.*: which rows of the DR file a run processes.
struct InputOptions {
  std::string path;                ///< DR file (absolute after loading; "" when not set)
  double data_fraction = 1.0;      ///< process the first floor(M * fraction) rows, in (0, 1]
  int max_rows = 0;                ///< then at most this many rows (0: no limit), >= 0
  bool heading_from_file = false;  ///< initial_heading_deg: file -> row 0's heading column
  common::DrReadOptions dr;        ///< input.columns (a text file's column names), input.spacing
  std::optional<common::GeoOrigin> origin;  ///< input.origin: KML / GeoJSON outputs when set
  /// input.prior_maps: earlier runs' folders whose terrain map this drive starts with
  /// (pipeline/prior_map_io.h); the start pose in their frame is input.initial_pose
  /// (FrontendOptions::start).
  std::vector<std::string> prior_maps;
  /// input.joint_prior_maps (`--joint`): the final solve frees the prior maps' drives too (their
  /// own odometry and closures, backend::Smoother::SetJointMap), and the run writes the new map
  /// (joint_map/K, pipeline/prior_map_io.h); false holds the map as the reference.
  bool joint_prior_maps = false;
};

/// Everything a Pipeline needs.
struct PipelineOptions {
  InputOptions input;
  /// frontend.*; frontend.initial_heading is input.initial_heading_deg in radians (replaced by
  /// row 0's heading column when input.heading_from_file).
  frontend::FrontendOptions frontend;
  std::string replay_normals;   ///< frontend.random.replay_normals (both or neither)
  std::string replay_uniforms;  ///< frontend.random.replay_uniforms
  backend::BackendOptions backend;  ///< backend.*
};

/// The table of input.* and frontend.* (common/option_table.h): the reader, the range checks and
/// README.md's key table come from it.
const common::OptionTable<PipelineOptions>& FrontendKeys();

/// Reads input.* and frontend.* into `options` (reference defaults for absent keys); throws
/// common::ConfigError naming the config file and key for wrong types and out-of-range values.
void ReadFrontendKeys(common::Config& config, PipelineOptions* options);

/// The table of backend.* (common/option_table.h): the reader, the range checks and
/// backend/README.md's key table come from it.
const common::OptionTable<backend::BackendOptions>& BackendKeys();

/// Reads every backend.* key (absent keys keep BackendOptions' defaults) and validates.
/// Throws common::ConfigError naming the key.
backend::BackendOptions ReadBackendOptions(common::Config& config);

/// input.*, frontend.* and backend.*. Does not check for unknown keys (other sections, such as
/// ins:, may still be read from the same config): call config.CheckAllKeysUsed() after.
PipelineOptions ReadPipelineOptions(common::Config& config);

/// The whole config of a run as `wheelslam run` reads it: the YAML file, then each "KEY=VALUE"
/// override in order; every key must be known (common::ConfigError otherwise). `effective`
/// (optional) receives the config with its effective values (config_effective.yaml).
PipelineOptions LoadPipelineOptions(const std::string& config_path,
                                    const std::vector<std::string>& overrides = {},
                                    common::Config* effective = nullptr);

/// The rows a run processes of a file of `rows_in_file` rows (input.data_fraction, then
/// input.max_rows).
int RowsToProcess(const InputOptions& input, size_t rows_in_file);

/// Refuses (common::ConfigError naming `config_source` and frontend.particles, exit 2) a run
/// whose memory estimate does not fit in the available memory (common/memory.h): the front-end
/// keeps about 16 bytes per particle and row (18 measured on the campus scenario at 1000 and
/// 4000 particles), two correlation windows per particle, and about 400 bytes per row.
void CheckRunMemory(const PipelineOptions& options, double rows_in_file,
                    const std::string& config_source);

}  // namespace wheelslam::pipeline
