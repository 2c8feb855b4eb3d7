#include "common/memory.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

#include "common/error.h"

namespace wheelslam::common {
namespace {

double ReadNumber(const char* path) {
  std::ifstream in(path);
  std::string text;
  if (!(in >> text) || text == "max") return std::numeric_limits<double>::infinity();
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  return end != text.c_str() ? v : std::numeric_limits<double>::infinity();
}

}  // namespace

double AvailableMemoryBytes() {
  if (const char* limit = std::getenv("WHEELSLAM_MEMORY_LIMIT_MB")) {
    char* end = nullptr;
    const double mb = std::strtod(limit, &end);
    if (end != limit && mb > 0.0) return mb * 1024.0 * 1024.0;
  }
  double available = std::numeric_limits<double>::infinity();
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  double kb = 0.0;
  std::string unit;
  while (meminfo >> key >> kb >> unit) {
    if (key == "MemAvailable:") {
      available = kb * 1024.0;
      break;
    }
  }
  const double cgroup_max = ReadNumber("/sys/fs/cgroup/memory.max");
  if (cgroup_max < std::numeric_limits<double>::infinity()) {
    available = std::min(available, cgroup_max - ReadNumber("/sys/fs/cgroup/memory.current"));
  }
  for (const int resource : {RLIMIT_AS, RLIMIT_DATA}) {
    rlimit rl{};
    if (getrlimit(resource, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY) {
      available = std::min(available, static_cast<double>(rl.rlim_cur));
    }
  }
  return available;
}

std::string FormatBytes(double bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 6) {
    bytes /= 1024.0;
    ++u;
  }
  char text[64];
  std::snprintf(text, sizeof text, u == 0 ? "%.0f %s" : "%.3g %s", bytes, units[u]);
  return text;
}

void CheckMemory(double estimate_bytes, const std::string& key, const std::string& what) {
  const double available = AvailableMemoryBytes();
  if (!(estimate_bytes <= available)) {
    throw ConfigError(key + ": " + what + " needs at least " + FormatBytes(estimate_bytes) + "; " +
                      FormatBytes(available) + " of memory available");
  }
}

}  // namespace wheelslam::common
