// Trajectory output in the TUM format (time x y z qx qy qz qw), x = north, y = east, z = 0.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "common/pose2.h"

namespace wheelslam::common {

struct Trajectory {
  std::vector<double> times;
  std::vector<Pose2> poses;
  size_t size() const { return poses.size(); }
};

void WriteTum(std::ostream& out, const Trajectory& trajectory);

/// Appends `value` with `precision` digits after the point (std::to_chars: exact and fast).
void AppendFixed(std::string* out, double value, int precision);
/// Appends `value` in the shortest form that reads back as the same double, or with `precision`
/// significant digits when given (> 0).
void AppendGeneral(std::string* out, double value, int precision = 0);

/// printf-style formatting into a std::string (for the writers' fixed-precision columns).
std::string Format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace wheelslam::common
