// Memory estimates before a run (issue 9): a size that passes validation but cannot fit (ten
// million particles, a 2 GB input, a 1000 km route, two billion false loops) is refused up front
// with one line naming the figure and the key, instead of running for minutes into bad_alloc.
#pragma once

#include <cstdint>
#include <string>

namespace wheelslam::common {

/// What this process can still allocate: the smallest of /proc/meminfo's MemAvailable, the
/// cgroup's memory.max minus memory.current, RLIMIT_AS and RLIMIT_DATA. The environment variable
/// WHEELSLAM_MEMORY_LIMIT_MB, when set, is used instead (tests, or a user capping a run).
double AvailableMemoryBytes();

/// "1.5 GiB", "640 MiB", "12 KiB".
std::string FormatBytes(double bytes);

/// Throws ConfigError "KEY: WHAT needs at least X; Y available" when estimate > available.
void CheckMemory(double estimate_bytes, const std::string& key, const std::string& what);

}  // namespace wheelslam::common
