// Reading and writing DR files (interfaces.md). Two formats, told apart by their content (not
// their name): binary, little-endian float64 x 4 per row (time, distance increment, heading
// increment, roll), and text (comma, semicolon, tab or space separated) whose columns are found
// by the names in its header line, or by a column list given instead (input.columns, --columns).
//
// Header names (case-insensitive; spaces and '-' read as '_'; a unit may follow as `_UNIT`,
// `[UNIT]` or `(UNIT)`, else the SI unit is assumed):
//   time               time, t, timestamp, stamp, gps_time, time_s           [s] (or ms)
//   distance           distance, distance_increment, d, dd, ds, dist,
//                      delta_distance, distance_delta, step                  [m]
//   heading increment  heading_increment, dphi, dheading, d_heading, dyaw,
//                      delta_heading, heading_delta, yaw_increment, dpsi     [rad] (or deg)
//   roll               roll, bank, roll_angle                                [rad] (or deg)
// Other columns are ignored (by name; "-" or "skip" in a column list); each of the four must
// appear exactly once.
//
// Rows are one every 0.5 m of travel (the front-end's windows count rows): every row after row 0
// must have a distance increment within 0.025 m of 0.5 m, or it is an error naming the row;
// DrSpacing::kResample instead resamples the rows to 0.5 m of travel (ResampleDrRows).
#pragma once

#include <string>
#include <vector>

#include "common/dr_types.h"

namespace wheelslam::common {

/// What to do with rows that are not 0.5 m of travel apart.
enum class DrSpacing { kCheck, kResample };

struct DrReadOptions {
  /// A text file's column names in file order (the header vocabulary above; "-" or "skip" for a
  /// column to ignore). Empty: the file's header line names them (and is then required).
  std::vector<std::string> columns;
  DrSpacing spacing = DrSpacing::kCheck;
};

/// The travelled distance between DR rows [m], and how far a row may be off it.
constexpr double kDrRowSpacingM = 0.5;
constexpr double kDrRowSpacingToleranceM = 0.025;

/// Reads and validates a DR file. Throws DataError naming the file and the 0-based row (and the
/// line for text files): size not a multiple of 32 bytes, a text file without a header (and no
/// column list), a column missing or named twice, wrong column count, non-numeric or
/// non-finite values, time going backwards, negative distance, |heading increment| >= pi after
/// row 0 (row 0 holds the absolute heading, |.| <= 2 pi), |roll| >= pi/2, fewer than 2 rows,
/// rows not 0.5 m apart (unless resampled).
DrSequence ReadDrFile(const std::string& path, const DrReadOptions& options = {});

/// True when the file's first 4 KiB look like text: no NUL byte (a binary DR file has eight in
/// row 0's zero distance) and almost no other control bytes. A missing file is not text.
bool IsTextDrFile(const std::string& path);

/// Splits a column list ("time,distance,dphi,roll", comma or space separated) and checks every
/// name against the vocabulary above. Returns the names, or throws ConfigError with `what`
/// (e.g. "key input.columns") and the reason.
std::vector<std::string> ParseDrColumnList(const std::string& list, const std::string& what);

/// Checks the rules above on rows already in memory (the reader and the simulator share them).
void ValidateDrRows(const std::vector<DrRow>& rows, const std::string& source);
/// The same rules for row `index` alone (`previous`: the row before it, nullptr for row 0).
void ValidateDrRow(const DrRow& row, const DrRow* previous, size_t index, const std::string& source);

/// Throws DataError naming the first row after row 0 whose distance increment is more than
/// kDrRowSpacingToleranceM from kDrRowSpacingM.
void CheckDrRowSpacing(const std::vector<DrRow>& rows, const std::string& source);

/// At most this many rows come out of ResampleDrRows (50,000 km of travel at 0.5 m).
constexpr double kMaxResampledRows = 1e8;

/// The rows resampled to one every `spacing_m` of travelled distance: row 0 kept; the heading
/// accumulated from row 0 (H_i = sum of the increments), the time and the roll interpolated
/// linearly in travelled distance; row k's heading increment is H(k s) - H((k-1) s). The
/// travel after the last whole step is dropped. Throws DataError ("row N: ...", without the
/// source) when that would be more than kMaxResampledRows.
std::vector<DrRow> ResampleDrRows(const std::vector<DrRow>& rows, double spacing_m);

/// The binary format as bytes (little-endian float64, 4 per row).
std::string EncodeDrBinary(const std::vector<DrRow>& rows);

}  // namespace wheelslam::common
