// map_rows.csv (prior_map_io.h).
#include "pipeline/prior_map_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/angles.h"
#include "common/error.h"
#include "common/sha256.h"

namespace wheelslam::pipeline {
namespace {

constexpr int kColumns = 8;
// Farther from the origin than any local frame on the earth goes (and within the filter's cells).
constexpr double kMaxMapExtentM = 1e7;

[[noreturn]] void Fail(const std::string& path, long line, const std::string& what) {
  throw common::DataError(path + (line > 0 ? ": line " + std::to_string(line) : std::string()) +
                          ": " + what);
}

// The line's kColumns comma-separated numbers into `v`.
void ParseLine(const std::string& text, const std::string& path, long line, double* v) {
  const char* p = text.c_str();
  for (int k = 0; k < kColumns; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(p, &end);
    if (end == p || !std::isfinite(v[k])) {
      Fail(path, line, "column " + std::to_string(k + 1) + " is not a finite number");
    }
    p = end;
    if (k + 1 < kColumns) {
      if (*p != ',') {
        Fail(path, line, "expected " + std::to_string(kColumns) + " columns (" + kMapRowsHeader +
                             "), found " + std::to_string(k + 1));
      }
      ++p;
    }
  }
  if (*p != '\0' && *p != '\r') {
    Fail(path, line, "expected " + std::to_string(kColumns) + " columns (" + kMapRowsHeader +
                         "), found more");
  }
}

}  // namespace

void WriteMapRows(std::ostream& out, const std::vector<common::DrRow>& rows,
                  const common::Trajectory& smoothed) {
  common::TextWriter csv(out);
  csv.Text(kMapRowsHeader);
  csv.Char('\n');
  std::string values;
  for (size_t i = 0; i < smoothed.size(); ++i) {
    const common::DrRow& r = rows[i];
    values.clear();
    for (const double v : {r.time, r.distance, r.heading_increment, r.roll}) {
      values += ',';
      common::AppendGeneral(&values, v);
    }
    csv.Int(static_cast<long long>(i));
    csv.Text(values);
    csv.PoseColumns(smoothed.poses[i]);
    csv.Char('\n');
  }
}

MapDrive ReadMapFolder(const std::string& folder) {
  const std::string path = (std::filesystem::path(folder) / "map_rows.csv").string();
  if (!std::filesystem::is_directory(folder)) {
    Fail(folder, 0, "not a folder (a prior map is an earlier run's output folder)");
  }
  std::ifstream in(path);
  if (!in) {
    Fail(path, 0, "missing: a prior map is the output folder of a run with the back-end "
                  "(backend.enabled: true), which writes map_rows.csv");
  }
  MapDrive drive = ReadMapRows(in, path);
  drive.folder = folder;
  return drive;
}

MapDrive ReadMapRows(std::istream& in, const std::string& path) {
  MapDrive drive;
  std::string text;
  long line = 0;
  if (!std::getline(in, text)) Fail(path, 0, "empty");
  ++line;
  if (!text.empty() && text.back() == '\r') text.pop_back();
  if (text != kMapRowsHeader) Fail(path, 1, "expected the header " + std::string(kMapRowsHeader));
  double v[kColumns];
  while (std::getline(in, text)) {
    ++line;
    if (in.eof()) Fail(path, line, "truncated (the last line has no newline)");
    ParseLine(text, path, line, v);
    const size_t i = drive.rows.size();
    if (v[0] != static_cast<double>(i)) {
      Fail(path, line, common::Format("row %.17g where row %zu was expected", v[0], i));
    }
    const common::DrRow row{v[1], v[2], v[3], v[4]};
    if (i > 0 && row.time < drive.rows.back().time) {
      Fail(path, line, common::Format("time %.6f s goes backwards (the row before: %.6f s)",
                                      row.time, drive.rows.back().time));
    }
    if (row.distance < 0.0) Fail(path, line, "negative distance");
    if (!(std::abs(row.roll) < 0.5 * common::kPi)) Fail(path, line, "|roll| >= 90 deg");
    if (!(std::abs(v[5]) < kMaxMapExtentM && std::abs(v[6]) < kMaxMapExtentM)) {
      Fail(path, line, common::Format("north/east beyond %g m of the map's origin", kMaxMapExtentM));
    }
    if (!(std::abs(v[7]) <= common::kTwoPi)) Fail(path, line, "|heading| > 360 deg");
    drive.rows.push_back(row);
    drive.poses.push_back({v[5], v[6], v[7]});
  }
  if (drive.rows.size() < 2) Fail(path, 0, "fewer than 2 rows");
  common::Sha256 hash;
  for (const common::DrRow& r : drive.rows) {
    for (const double v : {r.time, r.distance, r.heading_increment, r.roll}) {
      uint64_t bits = 0;
      std::memcpy(&bits, &v, sizeof bits);
      unsigned char bytes[8];
      for (int b = 0; b < 8; ++b) bytes[b] = static_cast<unsigned char>(bits >> (8 * b));
      hash.Update(bytes, sizeof bytes);
    }
  }
  drive.dr_sha256 = hash.HexDigest();
  return drive;
}

MapIdentity IdentityOf(const MapDrive& drive) {
  return {drive.folder, static_cast<int>(drive.rows.size()), drive.dr_sha256};
}

void WritePriorMaps(std::ostream& out, const std::vector<MapIdentity>& maps) {
  out << kPriorMapsHeader << "\n";
  for (size_t k = 0; k < maps.size(); ++k) {
    out << k + 1 << "," << maps[k].folder << "," << maps[k].rows << "," << maps[k].dr_sha256
        << "\n";
  }
}

frontend::PriorMap PriorMapOf(const std::vector<MapDrive>& drives) {
  frontend::PriorMap map;
  for (const MapDrive& d : drives) {
    frontend::PriorDrive& drive = map.drives.emplace_back();
    drive.poses = d.poses;
    drive.rolls.reserve(d.rows.size());
    for (const common::DrRow& r : d.rows) drive.rolls.push_back(r.roll);
  }
  return map;
}

std::string JointMapFolder(size_t k) { return "joint_map/" + std::to_string(k); }

}  // namespace wheelslam::pipeline
