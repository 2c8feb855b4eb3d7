// The history of a map folder for a joint solve (prior_map_io.h: ReadMapHistory, ConfigWithMaps):
// its closures (loops.csv), its start and maps (config_effective.yaml, prior_maps.csv). Apart
// from prior_map_io.cc, which reads map_rows.csv alone (and is fuzzed without the config reader).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "common/angles.h"
#include "common/config.h"
#include "common/error.h"
#include "pipeline/pipeline_options.h"
#include "pipeline/prior_map_io.h"

namespace wheelslam::pipeline {
namespace {

[[noreturn]] void Fail(const std::string& path, long line, const std::string& what) {
  throw common::DataError(path + (line > 0 ? ": line " + std::to_string(line) : std::string()) +
                          ": " + what);
}

// A line of comma-separated fields.
std::vector<std::string> SplitCsv(const std::string& text) {
  std::vector<std::string> fields(1);
  for (const char c : text) {
    if (c == ',') {
      fields.emplace_back();
    } else if (c != '\r') {
      fields.back() += c;
    }
  }
  return fields;
}

// The named columns of a CSV file with a header line: per line their values (`integer`: a row
// number). `why` says who reads the file, for the error of a missing one.
std::vector<std::vector<double>> ReadColumns(const std::string& path,
                                             const std::vector<const char*>& names,
                                             const std::vector<bool>& integer, const char* why) {
  std::ifstream in(path);
  if (!in) Fail(path, 0, std::string("missing: ") + why);
  std::string text;
  if (!std::getline(in, text)) Fail(path, 0, "empty");
  const std::vector<std::string> header = SplitCsv(text);
  std::vector<size_t> columns;
  for (const char* name : names) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) Fail(path, 1, std::string("no column ") + name);
    columns.push_back(static_cast<size_t>(it - header.begin()));
  }
  std::vector<std::vector<double>> out;
  long line = 1;
  while (std::getline(in, text)) {
    ++line;
    if (in.eof()) Fail(path, line, "truncated (the last line has no newline)");
    const std::vector<std::string> f = SplitCsv(text);
    if (f.size() != header.size()) {
      Fail(path, line, "expected " + std::to_string(header.size()) + " columns, found " +
                           std::to_string(f.size()));
    }
    std::vector<double>& values = out.emplace_back();
    for (size_t q = 0; q < columns.size(); ++q) {
      const std::string& field = f[columns[q]];
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      if (field.empty() || *end != '\0' || !std::isfinite(v) ||
          (integer[q] && (v != std::floor(v) || std::abs(v) > 2e9))) {
        Fail(path, line, std::string("column ") + names[q] + ": '" + field + "' is not " +
                             (integer[q] ? "a row number" : "a finite number"));
      }
      values.push_back(v);
    }
  }
  return out;
}

constexpr const char* kJointReads = "a joint solve (input.joint_prior_maps) reads each map's";

std::vector<common::LoopClosure> ReadLoopsCsv(const std::string& path) {
  const std::string why = std::string(kJointReads) + " closures";
  std::vector<common::LoopClosure> closures;
  for (const std::vector<double>& v :
       ReadColumns(path, {"row", "matched_row", "correlation", "n_above"},
                   {true, true, false, true}, why.c_str())) {
    const common::LoopClosure c{static_cast<int>(v[0]), static_cast<int>(v[1]), v[2],
                                static_cast<int>(v[3])};
    if (c.row < 0) continue;  // a map drive's own closure in a joint run: that map's
    if (c.matched_row >= c.row) {
      Fail(path, 0, "closure at row " + std::to_string(c.row) + ": matched_row " +
                        std::to_string(c.matched_row) + " is not before it");
    }
    closures.push_back(c);
  }
  std::stable_sort(closures.begin(), closures.end(),
                   [](const common::LoopClosure& a, const common::LoopClosure& b) {
                     return a.row < b.row;
                   });
  return closures;
}

}  // namespace

MapHistory ReadMapHistory(const MapDrive& drive) {
  MapHistory history;
  history.closures = ReadLoopsCsv((std::filesystem::path(drive.folder) / "loops.csv").string());
  const std::string config_path =
      (std::filesystem::path(drive.folder) / "config_effective.yaml").string();
  if (!std::filesystem::exists(config_path)) {
    Fail(config_path, 0, std::string("missing: ") + kJointReads + " start");
  }
  common::Config config = common::Config::FromFile(config_path);
  const PipelineOptions options = ReadPipelineOptions(config);
  const std::string identities = (std::filesystem::path(drive.folder) / "prior_maps.csv").string();
  if (std::filesystem::exists(identities)) {
    std::ifstream in(identities);
    std::string text;
    long line = 0;
    if (!std::getline(in, text) || (++line, text != kPriorMapsHeader)) {
      Fail(identities, 1, std::string("expected the header ") + kPriorMapsHeader);
    }
    while (std::getline(in, text)) {
      ++line;
      if (in.eof()) Fail(identities, line, "truncated (the last line has no newline)");
      // The folder may hold commas: the first field is the map, the last two the rows and hash.
      const size_t hash_at = text.rfind(','), rows_at = text.rfind(',', hash_at - 1);
      const size_t folder_at = text.find(',');
      if (hash_at == std::string::npos || rows_at == std::string::npos || rows_at <= folder_at) {
        Fail(identities, line, "expected 4 columns (" + std::string(kPriorMapsHeader) + ")");
      }
      MapIdentity m;
      m.folder = text.substr(folder_at + 1, rows_at - folder_at - 1);
      char* end = nullptr;
      const std::string rows = text.substr(rows_at + 1, hash_at - rows_at - 1);
      const long n = std::strtol(rows.c_str(), &end, 10);
      m.dr_sha256 = text.substr(hash_at + 1);
      if (!m.dr_sha256.empty() && m.dr_sha256.back() == '\r') m.dr_sha256.pop_back();
      if (rows.empty() || *end != '\0' || n < 2 || n > 2000000000 || m.dr_sha256.size() != 64) {
        Fail(identities, line, "expected a row count and a SHA-256");
      }
      m.rows = static_cast<int>(n);
      history.maps.push_back(m);
    }
  } else {
    for (const std::string& folder : options.input.prior_maps) history.maps.push_back(MapIdentity{folder, -1, ""});
  }
  const frontend::StartOptions& s = options.frontend.start;
  history.start_stds = s;
  history.start = {s.north_m, s.east_m,
                   common::WrapAngle(options.input.heading_from_file
                                         ? drive.rows[0].heading_increment
                                         : options.frontend.initial_heading)};
  if (options.input.origin && !options.input.prior_maps.empty()) {
    // A geo-referenced drive in a geo-referenced map started at its origin's place there.
    const std::optional<common::GeoOrigin> map = MapFrameOrigin(options.input.prior_maps.front());
    if (map) {
      const common::Pose2 start = StartOfOrigin(*options.input.origin, *map);
      history.start.north = start.north;
      history.start.east = start.east;
      history.start.heading = common::WrapAngle(history.start.heading + start.heading);
    }
  }
  return history;
}

common::Pose2 StartOfOrigin(const common::GeoOrigin& own, const common::GeoOrigin& map) {
  const Eigen::Vector2d at = common::LocalTangentPlane(map).ToLocal(
      {own.latitude_deg, own.longitude_deg, own.height_m});
  return {at.x(), at.y(), common::DegToRad(own.heading_deg - map.heading_deg)};
}

std::optional<common::GeoOrigin> MapFrameOrigin(const std::string& folder) {
  const std::filesystem::path dir(folder);
  const std::string config_path = (dir / "config_effective.yaml").string();
  if (!std::filesystem::exists(config_path)) {
    Fail(config_path, 0, "missing: input.origin with prior maps reads each map's origin");
  }
  common::Config config = common::Config::FromFile(config_path);
  const PipelineOptions options = ReadPipelineOptions(config);
  if (options.input.prior_maps.empty()) return options.input.origin;
  // Its rows are in its first map's frame.
  const std::string first = options.input.prior_maps.front();
  if (!std::filesystem::exists(std::filesystem::path(first) / "map_rows.csv")) {
    Fail(config_path, 0, "its first prior map " + first +
                             " is gone: the frame of its rows has no known origin");
  }
  return MapFrameOrigin(first);
}

std::string ConfigWithMaps(const std::string& folder, const std::vector<MapIdentity>& maps) {
  const std::string path = (std::filesystem::path(folder) / "config_effective.yaml").string();
  YAML::Node config = YAML::LoadFile(path);
  YAML::Node list(YAML::NodeType::Sequence);
  list.SetStyle(YAML::EmitterStyle::Flow);
  for (const MapIdentity& m : maps) list.push_back(m.folder);
  config["input"]["prior_maps"] = list;
  YAML::Emitter out;
  out << config;
  return std::string(out.c_str()) + "\n";
}

}  // namespace wheelslam::pipeline
