#include "common/dr_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"

namespace wheelslam::common {
namespace {

bool IsTextPathImpl(const std::string& path) {
  auto ends_with = [&](const char* suffix) {
    const size_t n = std::strlen(suffix);
    return path.size() >= n && path.compare(path.size() - n, n, suffix) == 0;
  };
  return ends_with(".csv") || ends_with(".txt") || ends_with(".CSV") || ends_with(".TXT");
}

double LoadLittleEndianDouble(const unsigned char* p) {
  uint64_t bits = 0;
  for (int b = 7; b >= 0; --b) bits = (bits << 8) | p[b];
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

void StoreLittleEndianDouble(double value, std::string* out) {
  uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  for (int b = 0; b < 8; ++b) out->push_back(static_cast<char>((bits >> (8 * b)) & 0xFF));
}

// Splits on commas/semicolons when present, else on whitespace; trims each field.
std::vector<std::string> Fields(const std::string& raw) {
  std::string line = raw;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> fields;
  const bool delimited = line.find_first_of(",;") != std::string::npos;
  if (delimited) {
    std::string field;
    for (char c : line) {
      if (c == ',' || c == ';') {
        fields.push_back(field);
        field.clear();
      } else {
        field.push_back(c);
      }
    }
    fields.push_back(field);
    for (std::string& f : fields) {
      const auto b = f.find_first_not_of(" \t");
      const auto e = f.find_last_not_of(" \t");
      f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
    }
  } else {
    std::istringstream in(line);
    std::string f;
    while (in >> f) fields.push_back(f);
  }
  return fields;
}

bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size();
}

std::string Where(const std::string& source, size_t row) {
  return source + ": row " + std::to_string(row);
}

DrSequence ReadBinary(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw DataError(path + ": cannot open DR file");
  const std::streamoff size = in.tellg();
  if (size < 0) throw DataError(path + ": cannot read DR file");
  if (size == 0) throw DataError(path + ": empty DR file");
  const size_t bytes = static_cast<size_t>(size);
  if (bytes % 32 != 0) {
    throw DataError(path + ": truncated: size " + std::to_string(bytes) +
                    " bytes is not a multiple of 32 (4 float64 per row); " +
                    std::to_string(bytes / 32) + " complete rows, then " +
                    std::to_string(bytes % 32) + " stray bytes");
  }
  in.seekg(0);
  DrSequence seq;
  seq.source = path;
  const size_t n = bytes / 32;
  seq.rows.resize(n);
  // In blocks, decoded as they come (the file is not held whole a second time).
  constexpr size_t kBlockRows = 2048;
  std::vector<unsigned char> block(kBlockRows * 32);
  for (size_t first = 0; first < n; first += kBlockRows) {
    const size_t count = std::min(kBlockRows, n - first);
    if (!in.read(reinterpret_cast<char*>(block.data()), static_cast<std::streamsize>(count * 32))) {
      throw DataError(path + ": read failed at row " + std::to_string(first));
    }
    const unsigned char* p = block.data();
    for (size_t i = first; i < first + count; ++i, p += 32) {
      seq.rows[i] = {LoadLittleEndianDouble(p), LoadLittleEndianDouble(p + 8),
                     LoadLittleEndianDouble(p + 16), LoadLittleEndianDouble(p + 24)};
    }
  }
  return seq;
}

DrSequence ReadText(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot open DR file");
  DrSequence seq;
  seq.source = path;
  std::string line;
  size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    std::vector<std::string> fields = Fields(line);
    if (fields.empty() || (fields.size() == 1 && fields[0].empty())) continue;
    if (fields[0].rfind("#", 0) == 0) continue;
    const std::string where =
        path + ": line " + std::to_string(line_number) + " (row " + std::to_string(seq.rows.size()) + ")";
    double values[4];
    bool numeric = fields.size() == 4;
    for (size_t c = 0; numeric && c < 4; ++c) numeric = ParseDouble(fields[c], &values[c]);
    if (!numeric) {
      bool any_number = false;
      for (const std::string& f : fields) {
        double v;
        any_number = any_number || ParseDouble(f, &v);
      }
      if (seq.rows.empty() && line_number == 1 && !any_number) continue;  // header line
      if (fields.size() != 4) {
        throw DataError(where + ": expected 4 columns (time, distance, heading increment, roll), got " +
                        std::to_string(fields.size()));
      }
      for (size_t c = 0; c < 4; ++c) {
        if (!ParseDouble(fields[c], &values[c])) {
          throw DataError(where + ": column " + std::to_string(c + 1) + ": '" + fields[c] +
                          "' is not a number");
        }
      }
    }
    seq.rows.push_back({values[0], values[1], values[2], values[3]});
  }
  if (seq.rows.empty()) throw DataError(path + ": empty DR file (no data rows)");
  return seq;
}

}  // namespace

bool IsTextDrPath(const std::string& path) { return IsTextPathImpl(path); }

void ValidateDrRow(const DrRow& r, const DrRow* previous, size_t i, const std::string& source) {
  const double values[4] = {r.time, r.distance, r.heading_increment, r.roll};
  static const char* kNames[4] = {"time", "distance", "heading increment", "roll"};
  for (int c = 0; c < 4; ++c) {
    if (!std::isfinite(values[c])) {
      throw DataError(Where(source, i) + ": " + kNames[c] + " is not finite (" +
                      std::to_string(values[c]) + ")");
    }
  }
  if (previous != nullptr && r.time < previous->time) {
    throw DataError(Where(source, i) + ": time goes backwards (" + std::to_string(r.time) +
                    " s after " + std::to_string(previous->time) + " s)");
  }
  if (r.distance < 0.0) {
    throw DataError(Where(source, i) + ": negative distance increment " +
                    std::to_string(r.distance) + " m");
  }
  const double heading_limit = i == 0 ? 2.0 * kPi : kPi;
  const bool heading_ok = i == 0 ? std::abs(r.heading_increment) <= heading_limit
                                 : std::abs(r.heading_increment) < heading_limit;
  if (!heading_ok) {
    throw DataError(Where(source, i) + ": heading increment " +
                    std::to_string(r.heading_increment) + " rad out of range (|.| " +
                    (i == 0 ? "<= 2 pi for row 0" : "< pi") + ")");
  }
  if (std::abs(r.roll) >= kPi / 2.0) {
    throw DataError(Where(source, i) + ": roll " + std::to_string(r.roll) +
                    " rad out of range (|roll| < pi/2)");
  }
}

void ValidateDrRows(const std::vector<DrRow>& rows, const std::string& source) {
  if (rows.size() < 2) {
    throw DataError(source + ": " + std::to_string(rows.size()) +
                    " rows; at least 2 are needed (row 0 carries no motion)");
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    ValidateDrRow(rows[i], i > 0 ? &rows[i - 1] : nullptr, i, source);
  }
}

DrSequence ReadDrFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && status.type() != std::filesystem::file_type::not_found &&
      !std::filesystem::is_regular_file(status)) {
    throw DataError(path + ": not a regular file");  // a folder's "size" is 2^63 - 1
  }
  DrSequence seq = IsTextDrPath(path) ? ReadText(path) : ReadBinary(path);
  ValidateDrRows(seq.rows, path);
  return seq;
}

std::string EncodeDrBinary(const std::vector<DrRow>& rows) {
  std::string out;
  out.reserve(rows.size() * 32);
  for (const DrRow& r : rows) {
    StoreLittleEndianDouble(r.time, &out);
    StoreLittleEndianDouble(r.distance, &out);
    StoreLittleEndianDouble(r.heading_increment, &out);
    StoreLittleEndianDouble(r.roll, &out);
  }
  return out;
}

}  // namespace wheelslam::common
