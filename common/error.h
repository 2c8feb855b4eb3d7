// Error types carried from where input is read to main, which maps them to exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace wheelslam::common {

/// The exit codes of every command (README, "Exit codes"):
///   0 success;
///   1 a failure of the run itself: writing the outputs (disk full, a swap that failed), the
///     solver module missing or broken, an internal error;
///   2 usage or configuration: a bad option, config key or value, malformed YAML, a scenario
///     that does not drive, an input or output path that cannot be used (empty, a folder, a
///     FIFO), a run that would not fit in memory;
///   3 input data: a missing, unreadable, truncated or invalid DR, g2o or ground-truth file.
enum class ExitCode : int { kSuccess = 0, kFailure = 1, kUsageOrConfig = 2, kData = 3 };

/// `text` safe for a one-line message on a terminal: printable ASCII and valid UTF-8 (not C1
/// controls) kept, every other byte (newlines, escapes, binary) written as \xNN.
std::string Printable(const std::string& text);

/// Bad configuration or usage: an unknown key, a value out of range, malformed YAML.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

/// Unreadable or invalid input data: a truncated file, NaN, time going backwards.
class DataError : public std::runtime_error {
 public:
  explicit DataError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace wheelslam::common
