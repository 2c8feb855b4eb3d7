// Provenance of the program and of a run (summary.json "provenance", `wheelslam --version`):
// the version, the git commit it was built from (captured at build time, with a dirty flag for
// uncommitted changes to tracked files), the build type and compiler, the versions of Ceres,
// Eigen, yaml-cpp and SuiteSparse it was built against; per run the command line, the UTC time
// and the SHA-256 of the input.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace wheelslam::apps {

struct BuildInfo {
  const char* version;
  const char* git_commit;  ///< "unknown" outside a git checkout
  bool git_dirty;
  const char* build_type;
  const char* compiler;
  const char* ceres;
  const char* eigen;
  const char* yaml_cpp;
  const char* suitesparse;
};

/// Generated at build time (build_info.cc in the build folder).
const BuildInfo& GetBuildInfo();

/// The text of `wheelslam --version`.
std::string VersionText();

/// The program's arguments as given (main sets them), for the provenance.
void SetCommandLine(int argc, char** argv);
const std::vector<std::string>& CommandLine();

/// summary.json's "provenance": the build, the command line (shell-quoted), the UTC time
/// (ISO 8601) and the SHA-256 of `input_path` (the file the run read).
nlohmann::json Provenance(const std::string& input_path);

}  // namespace wheelslam::apps
