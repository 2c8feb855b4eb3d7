#include "common/trajectory_io.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace wheelslam::common {

std::string Format(const char* fmt, ...) {
  char buffer[512];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  if (n >= 0 && static_cast<size_t>(n) < sizeof buffer) return std::string(buffer, n);
  std::string big(static_cast<size_t>(n) + 1, '\0');
  va_start(args, fmt);
  std::vsnprintf(big.data(), big.size(), fmt, args);
  va_end(args);
  big.resize(n);
  return big;
}

void WriteTum(std::ostream& out, const Trajectory& trajectory) {
  out << "# time x(north) y(east) z qx qy qz qw\n";
  for (size_t i = 0; i < trajectory.size(); ++i) {
    const Pose2& p = trajectory.poses[i];
    // Rotation by the heading about z: q = (0, 0, sin(h/2), cos(h/2)).
    out << Format("%.6f %.9f %.9f 0 0 0 %.12f %.12f\n", trajectory.times[i], p.north, p.east,
                  std::sin(0.5 * p.heading), std::cos(0.5 * p.heading));
  }
}

}  // namespace wheelslam::common
