// Input paths checked before any work (issue 9): an empty path, a folder, a FIFO or a device is
// a usage error naming the option, not a hang or a confusing read error later.
#pragma once

#include <string>

namespace wheelslam::common {

/// Throws ConfigError ("OPTION PATH: ...") when `path` is empty or names something other than a
/// regular file (a folder, a FIFO, a device, a socket). A missing file is left to the reader,
/// which reports it with its own exit code.
void CheckInputPath(const std::string& path, const std::string& option);

}  // namespace wheelslam::common
