// Error types carried from where input is read to main, which maps them to exit codes.
#pragma once

#include <stdexcept>
#include <string>

namespace wheelslam::common {

enum class ExitCode : int { kSuccess = 0, kFailure = 1, kUsageOrConfig = 2, kData = 3 };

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
