// Provenance: `wheelslam --version` and summary.json's "provenance" name the commit the program
// was built from, the build and the libraries, and a run's command line, UTC time and input
// checksum.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/sha256.h"

namespace wheelslam {
namespace {

namespace fs = std::filesystem;

std::string Output(const std::string& command) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  pclose(pipe);
  return out;
}

std::string GitHead() {
  if (!fs::exists(fs::path(WHEELSLAM_SOURCE_DIR) / ".git")) return "";
  std::string head = Output("git -C " + std::string(WHEELSLAM_SOURCE_DIR) + " rev-parse HEAD 2>/dev/null");
  while (!head.empty() && (head.back() == '\n' || head.back() == '\r')) head.pop_back();
  return head;
}

// The commit a binary names is HEAD, or (built, then committed without rebuilding) one of its
// ancestors: a real commit of this repository either way.
bool IsHeadOrAncestor(const std::string& commit) {
  const std::string head = GitHead();
  if (commit == head) return true;
  return std::system(("git -C " + std::string(WHEELSLAM_SOURCE_DIR) + " merge-base --is-ancestor " +
                      commit + " HEAD 2>/dev/null").c_str()) == 0;
}

TEST(ProvenanceTest, VersionNamesCommitBuildAndLibraries) {
  const std::string text = Output(std::string(WHEELSLAM_EXE_PATH) + " --version");
  EXPECT_EQ(text.rfind("wheelslam 0.", 0), 0u) << text;
  EXPECT_TRUE(std::regex_search(text, std::regex("\ncommit ([0-9a-f]{40}|unknown)"))) << text;
  EXPECT_TRUE(std::regex_search(text, std::regex("\nbuild [A-Za-z]+, ")))
      << text;
  EXPECT_TRUE(std::regex_search(
      text, std::regex("Ceres [0-9]+\\.[0-9]+\\.[0-9]+, Eigen [0-9]+\\.[0-9]+\\.[0-9]+, "
                       "yaml-cpp [0-9]+\\.[0-9]+\\.[0-9]+, SuiteSparse [0-9]+\\.[0-9]+")))
      << text;
  if (!GitHead().empty()) {
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, std::regex("\ncommit ([0-9a-f]{40})"))) << text;
    EXPECT_TRUE(IsHeadOrAncestor(m[1].str())) << text << " vs HEAD " << GitHead();
  }
}

TEST(ProvenanceTest, SummaryHasCommandLineTimeAndInputChecksum) {
  const fs::path dir = fs::temp_directory_path() / ("wheelslam_provenance_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string exe = WHEELSLAM_EXE_PATH;
  ASSERT_EQ(std::system((exe + " simulate --scenario default --set plan.laps=1 --output " +
                         (dir / "sim").string() + " >/dev/null 2>&1").c_str()),
            0);
  const std::string dr = (dir / "sim" / "dr.bin").string();
  const std::string run = exe + " run --config " + WHEELSLAM_SOURCE_DIR +
                          "/config/default.yaml --input " + dr +
                          " --particles 10 --set backend.enabled=false --quiet --output " +
                          (dir / "run").string();
  ASSERT_EQ(std::system(run.c_str()), 0);
  std::ifstream in(dir / "run" / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in);
  const nlohmann::json& p = summary.at("provenance");
  EXPECT_EQ(p.at("input_sha256").get<std::string>(), common::Sha256File(dr));
  EXPECT_EQ(p.at("input").get<std::string>(), fs::absolute(dr).lexically_normal().string());
  const std::string command = p.at("command_line").get<std::string>();
  EXPECT_NE(command.find(" run --config "), std::string::npos) << command;
  EXPECT_NE(command.find("--particles 10 --set backend.enabled=false"), std::string::npos) << command;
  EXPECT_TRUE(std::regex_match(p.at("utc_time").get<std::string>(),
                               std::regex("20[0-9]{2}-[01][0-9]-[0-3][0-9]T[0-2][0-9]:[0-5][0-9]:[0-6][0-9]Z")))
      << p.at("utc_time");
  EXPECT_FALSE(p.at("libraries").at("ceres").get<std::string>().empty());
  EXPECT_EQ(p.at("version"), summary.at("version"));
  if (!GitHead().empty()) {
    EXPECT_TRUE(IsHeadOrAncestor(p.at("git_commit").get<std::string>()));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wheelslam
