// Provenance (build_info.h).
#include "apps/build_info.h"

#include <ctime>

#include "common/sha256.h"

namespace wheelslam::apps {
namespace {

std::vector<std::string>& Arguments() {
  static std::vector<std::string> arguments;
  return arguments;
}

// POSIX shell quoting where needed: the command line can be pasted back.
std::string Quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=:,+@%") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string VersionText() {
  const BuildInfo& b = GetBuildInfo();
  return std::string("wheelslam ") + b.version + "\ncommit " + b.git_commit +
         (b.git_dirty ? " (with uncommitted changes)" : "") + "\nbuild " + b.build_type + ", " +
         b.compiler + "\nCeres " + b.ceres + ", Eigen " + b.eigen + ", yaml-cpp " + b.yaml_cpp +
         ", SuiteSparse " + b.suitesparse;
}

void SetCommandLine(int argc, char** argv) {
  Arguments().assign(argv, argv + argc);
}

const std::vector<std::string>& CommandLine() { return Arguments(); }

nlohmann::json Provenance(const std::string& input_path) {
  const BuildInfo& b = GetBuildInfo();
  std::string command;
  for (const std::string& a : CommandLine()) command += (command.empty() ? "" : " ") + Quote(a);
  char utc[32] = "";
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  if (gmtime_r(&now, &tm) != nullptr) std::strftime(utc, sizeof utc, "%Y-%m-%dT%H:%M:%SZ", &tm);
  nlohmann::json j;
  j["version"] = b.version;
  j["git_commit"] = b.git_commit;
  j["git_dirty"] = b.git_dirty;
  j["build_type"] = b.build_type;
  j["compiler"] = b.compiler;
  j["libraries"] = {{"ceres", b.ceres}, {"eigen", b.eigen}, {"yaml-cpp", b.yaml_cpp},
                    {"suitesparse", b.suitesparse}};
  j["command_line"] = command;
  j["utc_time"] = utc;
  j["input"] = input_path;
  j["input_sha256"] = common::Sha256File(input_path);
  return j;
}

}  // namespace wheelslam::apps
