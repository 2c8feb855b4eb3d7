#include "ins/imu_reader.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"
#include "ins/csv_fields.h"

namespace wheelslam::ins {
namespace {

using common::ConfigError;
using common::DataError;

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Checks one sample against the rules and appends it (or drops it when saturated and allowed).
class Checker {
 public:
  Checker(const std::string& path, const ImuFileOptions& options, ImuData* data)
      : path_(path), options_(options), data_(data) {}

  void Add(const ImuSample& s, long row, const char* row_word) {
    const auto fail = [&](const std::string& what) {
      throw DataError(path_ + ": " + row_word + " " + std::to_string(row) + ": " + what);
    };
    if (!std::isfinite(s.time) || !s.gyro.allFinite() || !s.accel.allFinite()) {
      fail("non-finite value (NaN or infinity)");
    }
    const double g = s.gyro.cwiseAbs().maxCoeff();
    const double a = s.accel.cwiseAbs().maxCoeff();
    if (g > options_.gyro_limit_radps || a > options_.accel_limit_mps2) {
      if (options_.drop_saturated) {
        ++data_->dropped_saturated;
        return;
      }
      fail("saturated sample (|gyro| " + std::to_string(g) + " rad/s, limit " +
           std::to_string(options_.gyro_limit_radps) + "; |accel| " + std::to_string(a) +
           " m/s^2, limit " + std::to_string(options_.accel_limit_mps2) + ")");
    }
    if (!data_->samples.empty()) {
      const double dt = s.time - data_->samples.back().time;
      if (!(dt > 0.0)) {
        fail("time does not increase (" + std::to_string(s.time) + " s after " +
             std::to_string(data_->samples.back().time) + " s)");
      }
      if (dt > options_.max_gap_s) {
        fail("gap of " + std::to_string(dt) + " s before this sample (max_gap_s " +
             std::to_string(options_.max_gap_s) + ")");
      }
    }
    data_->samples.push_back(s);
    data_->rows.push_back(row);
  }

 private:
  const std::string& path_;
  const ImuFileOptions& options_;
  ImuData* data_;
};

ImuData ReadBinary(const std::string& path, const ImuFileOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open IMU file");
  in.seekg(0, std::ios::end);
  const std::streamoff bytes = in.tellg();
  in.seekg(0);
  constexpr std::streamoff kRecord = 7 * sizeof(double);
  if (bytes % kRecord != 0) {
    throw DataError(path + ": size " + std::to_string(bytes) +
                    " bytes is not a multiple of 56 (7 float64 per sample): truncated or not "
                    "a Wheel-INS IMU file");
  }
  const size_t n = static_cast<size_t>(bytes / kRecord);
  std::vector<double> raw(7 * n);
  if (!in.read(reinterpret_cast<char*>(raw.data()), bytes)) {
    throw DataError(path + ": read error");
  }
  ImuData data;
  data.source = path;
  data.samples.reserve(n);
  data.rows.reserve(n);
  Checker checker(path, options, &data);
  for (size_t i = 0; i < n; ++i) {
    const double* r = &raw[7 * i];
    ImuSample s;
    s.time = r[0];
    s.gyro = Eigen::Vector3d(r[1], r[2], r[3]);
    s.accel = Eigen::Vector3d(r[4], r[5], r[6]);
    checker.Add(s, static_cast<long>(i), "record");
  }
  return data;
}

ImuData ReadCsv(const std::string& path, const ImuFileOptions& options) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open IMU file");
  std::string line;
  long line_no = 0;
  const std::vector<std::string> header = ReadCsvHeader(in, &line_no);
  if (header.empty()) throw DataError(path + ": no header line (expected named columns)");
  const auto column = [&](const std::string& name, const char* key) {
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    throw DataError(path + ": line " + std::to_string(line_no) + ": no column '" + name +
                    "' (imu." + key + ") in the header");
  };
  int idx[7];
  idx[0] = column(options.time_column, "time_column");
  const char* gyro_keys[3] = {"gyro_columns[0]", "gyro_columns[1]", "gyro_columns[2]"};
  const char* accel_keys[3] = {"accel_columns[0]", "accel_columns[1]", "accel_columns[2]"};
  for (int k = 0; k < 3; ++k) idx[1 + k] = column(options.gyro_columns[k], gyro_keys[k]);
  for (int k = 0; k < 3; ++k) idx[4 + k] = column(options.accel_columns[k], accel_keys[k]);
  const bool has_heading = !options.heading_column.empty();
  const int heading_idx = has_heading ? column(options.heading_column, "heading_column") : -1;
  const double heading_scale = options.heading_unit == "deg" ? common::DegToRad(1.0) : 1.0;
  const double gyro_scale = options.gyro_unit == "deg/s" ? common::DegToRad(1.0) : 1.0;
  const double accel_scale = options.accel_unit == "g" ? 9.80665 : 1.0;

  ImuData data;
  data.source = path;
  Checker checker(path, options, &data);
  int skipped = 0;
  std::vector<double> values(7);
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = TrimBlanks(line);
    if (t.empty()) continue;
    const std::vector<std::string> fields = SplitComma(t);
    if (fields.size() != header.size()) {
      throw DataError(path + ": line " + std::to_string(line_no) + ": " +
                      std::to_string(fields.size()) + " columns, the header has " +
                      std::to_string(header.size()));
    }
    if (skipped < options.skip_rows) {
      ++skipped;
      continue;
    }
    for (int k = 0; k < 7; ++k) {
      const std::string& f = fields[idx[k]];
      char* end = nullptr;
      values[k] = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size()) {
        throw DataError(path + ": line " + std::to_string(line_no) + ": column '" +
                        header[idx[k]] + "': not a number: '" + f + "'");
      }
    }
    double heading = 0.0;
    if (has_heading) {
      const std::string& f = fields[heading_idx];
      char* end = nullptr;
      heading = std::strtod(f.c_str(), &end) * heading_scale;
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(heading)) {
        throw DataError(path + ": line " + std::to_string(line_no) + ": column '" +
                        header[heading_idx] + "': not a finite number: '" + f + "'");
      }
    }
    ImuSample s;
    s.time = values[0] * options.time_scale;
    s.gyro = gyro_scale * Eigen::Vector3d(values[1], values[2], values[3]);
    s.accel = accel_scale * Eigen::Vector3d(values[4], values[5], values[6]);
    const size_t kept = data.samples.size();
    checker.Add(s, line_no, "line");
    if (has_heading && data.samples.size() > kept) data.heading.push_back(heading);
  }
  return data;
}

}  // namespace

void ImuFileOptions::Validate(const std::string& prefix) const {
  const auto fail = [&](const std::string& key, const std::string& rule) {
    throw ConfigError("key " + prefix + key + ": " + rule);
  };
  if (format != "auto" && format != "binary" && format != "csv") {
    fail("format", "expected auto, binary or csv, got '" + format + "'");
  }
  if (!(time_scale > 0.0)) fail("time_scale", "must be > 0");
  if (gyro_unit != "rad/s" && gyro_unit != "deg/s") {
    fail("gyro_unit", "expected rad/s or deg/s, got '" + gyro_unit + "'");
  }
  if (accel_unit != "m/s^2" && accel_unit != "g") {
    fail("accel_unit", "expected m/s^2 or g, got '" + accel_unit + "'");
  }
  if (skip_rows < 0) fail("skip_rows", "must be >= 0");
  if (heading_unit != "deg" && heading_unit != "rad") {
    fail("heading_unit", "expected deg or rad, got '" + heading_unit + "'");
  }
  if (!(gyro_limit_radps > 0.0)) fail("gyro_limit_dps", "must be > 0");
  if (!(accel_limit_mps2 > 0.0)) fail("accel_limit_mps2", "must be > 0");
  if (!(max_gap_s > 0.0)) fail("max_gap_s", "must be > 0");
}

ImuData ReadImuFile(const std::string& path, const ImuFileOptions& options) {
  std::string format = options.format;
  if (format == "auto") format = EndsWith(path, ".csv") || EndsWith(path, ".txt") ? "csv" : "binary";
  if (format != "csv" && !options.heading_column.empty()) {
    throw ConfigError("key ins.imu_file.heading_column: '" + options.heading_column +
                      "': a heading column needs a CSV file, " + path + " is read as binary");
  }
  ImuData data = format == "csv" ? ReadCsv(path, options) : ReadBinary(path, options);
  if (data.samples.size() < 2) throw DataError(path + ": fewer than 2 IMU samples");
  return data;
}

}  // namespace wheelslam::ins
