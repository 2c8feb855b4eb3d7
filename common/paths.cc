#include "common/paths.h"

#include <filesystem>
#include <system_error>

#include "common/error.h"

namespace wheelslam::common {

void CheckInputPath(const std::string& path, const std::string& option) {
  namespace fs = std::filesystem;
  if (path.empty()) throw ConfigError(option + ": empty path");
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || status.type() == fs::file_type::not_found) return;
  if (fs::is_regular_file(status)) return;
  const char* kind = fs::is_directory(status) ? "a folder"
                     : fs::is_fifo(status)    ? "a FIFO"
                                              : "not a regular file";
  throw ConfigError(option + " " + path + ": is " + std::string(kind) + ", expected a file");
}

}  // namespace wheelslam::common
