// Maps the `input.*` and `frontend.*` config keys (interfaces.md) to the front-end's options.
// YAML is read here and nowhere in frontend/.
#pragma once

#include <optional>
#include <string>

#include "common/config.h"
#include "common/dr_io.h"
#include "common/geodetic.h"
#include "frontend/frontend_options.h"

namespace wheelslam::apps {

struct InputOptions {
  std::string path;              ///< DR file (absolute after loading)
  double data_fraction = 1.0;    ///< process the first floor(M * fraction) rows, in (0, 1]
  int max_rows = 0;                ///< then at most this many rows (0: no limit), >= 0
  bool heading_from_file = false;  ///< initial_heading_deg: file -> row 0's heading column
  common::DrReadOptions dr;        ///< input.columns (a text file's column names), input.spacing
  std::optional<common::GeoOrigin> origin;  ///< input.origin: KML / GeoJSON outputs when set
};

struct RunOptions {
  InputOptions input;
  frontend::FrontendOptions frontend;
  std::string replay_normals;   ///< frontend.random.replay_normals (both or neither)
  std::string replay_uniforms;  ///< frontend.random.replay_uniforms
};

/// Reads input.* and frontend.* with the reference defaults; throws common::ConfigError naming the
/// config file and key for wrong types and out-of-range values.
RunOptions ReadRunOptions(common::Config& config);

}  // namespace wheelslam::apps
