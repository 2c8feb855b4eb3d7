// Reading and writing DR files (interfaces.md): binary little-endian float64 x 4 per row, or text
// (.csv/.txt, comma or whitespace separated, optional header line) with the same four columns.
#pragma once

#include <string>
#include <vector>

#include "common/dr_types.h"

namespace wheelslam::common {

/// Reads and validates a DR file. Throws DataError naming the file and the 0-based row (and the
/// line for text files): size not a multiple of 32 bytes, wrong column count, non-numeric or
/// non-finite values, time going backwards, negative distance, |heading increment| >= pi after
/// row 0 (row 0 holds the absolute heading, |.| <= 2 pi), |roll| >= pi/2, fewer than 2 rows.
DrSequence ReadDrFile(const std::string& path);

/// True for the text format's names (.csv, .txt, any case of those), false for binary.
bool IsTextDrPath(const std::string& path);

/// Checks the rules above on rows already in memory (the reader and the simulator share them).
void ValidateDrRows(const std::vector<DrRow>& rows, const std::string& source);
/// The same rules for row `index` alone (`previous`: the row before it, nullptr for row 0).
void ValidateDrRow(const DrRow& row, const DrRow* previous, size_t index, const std::string& source);

/// The binary format as bytes (little-endian float64, 4 per row).
std::string EncodeDrBinary(const std::vector<DrRow>& rows);

}  // namespace wheelslam::common
