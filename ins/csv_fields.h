// The comma-separated text both of the ins readers take (IMU samples, heading tracks): fields
// trimmed of blanks, and the header line found after blank lines, `#` comments and a `sep=` line.
#pragma once

#include <istream>
#include <string>
#include <vector>

namespace wheelslam::ins {

/// `s` without leading and trailing spaces, tabs and carriage returns.
std::string TrimBlanks(const std::string& s);

/// The comma-separated fields of `line`, each trimmed; a trailing comma gives an empty last field.
std::vector<std::string> SplitComma(const std::string& line);

/// Reads lines from `in` up to the first that is not blank, a `#` comment or a `sep=` line and
/// returns its fields (empty at the end of the stream); `*line_no` counts the lines read.
std::vector<std::string> ReadCsvHeader(std::istream& in, long* line_no);

}  // namespace wheelslam::ins
