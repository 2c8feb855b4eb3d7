// `wheelslam posegraph` end to end on a tiny graph: exit codes, output, no partial files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "backend/g2o_io.h"

namespace wheelslam::backend {
namespace {

namespace fs = std::filesystem;

class PosegraphCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("posegraph_cli_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));  // two test runs on one machine must not share it
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A square of 4 poses with drifting initial guesses and one loop edge (3 -> 0).
    Write("square.g2o",
          "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1.1 0.1 1.6\nVERTEX_SE2 2 1.2 1.2 3.2\n"
          "VERTEX_SE2 3 0.1 1.3 -1.4\n"
          "EDGE_SE2 0 1 1 0 1.5707963 100 0 0 100 0 100\n"
          "EDGE_SE2 1 2 1 0 1.5707963 100 0 0 100 0 100\n"
          "EDGE_SE2 2 3 1 0 1.5707963 100 0 0 100 0 100\n"
          "EDGE_SE2 3 0 1 0 1.5707963 100 0 0 100 0 100\n");
    Write("truth.txt", "0 0 0\n1 0 1.5707963\n1 1 3.1415926\n0 1 -1.5707963\n");
  }
  void TearDown() override { fs::remove_all(dir_); }

  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  /// Runs the executable; returns its exit code, stdout+stderr in *output.
  int Run(const std::string& args, std::string* output = nullptr) {
    const std::string log = Path("log.txt");
    const std::string command =
        std::string(WHEELSLAM_EXE_PATH) + " posegraph " + args + " > " + log + " 2>&1";
    const int status = std::system(command.c_str());
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    if (output != nullptr) *output = text.str();
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
};

TEST_F(PosegraphCliTest, SolvesAndReports) {
  std::string out;
  ASSERT_EQ(Run("--input " + Path("square.g2o") + " --output " + Path("solved.g2o") +
                    " --ground-truth " + Path("truth.txt"),
                &out),
            0)
      << out;
  EXPECT_NE(out.find("4 nodes, 4 edges (1 loops), loss dcs"), std::string::npos) << out;
  EXPECT_NE(out.find("converged"), std::string::npos) << out;
  EXPECT_NE(out.find("position RMSE"), std::string::npos) << out;
  const G2oGraph solved = ReadG2oFile(Path("solved.g2o"));
  ASSERT_EQ(solved.poses.size(), 4u);
  EXPECT_NEAR(solved.poses[2].north, 1.0, 1e-4);
  EXPECT_NEAR(solved.poses[2].east, 1.0, 1e-4);
  EXPECT_EQ(solved.edges.size(), 4u);
  for (const char* loss : {"none", "huber", "cauchy"}) {
    EXPECT_EQ(Run("--input " + Path("square.g2o") + " --output " + Path("solved.g2o") +
                      " --quiet --loss " + loss,
                  &out),
              0)
        << out;
    EXPECT_TRUE(out.empty()) << out;
  }
}

TEST_F(PosegraphCliTest, UsageErrorsExitTwo) {
  std::string out;
  EXPECT_EQ(Run("--output " + Path("x.g2o"), &out), 2) << out;  // --input missing
  EXPECT_EQ(
      Run("--input " + Path("square.g2o") + " --output " + Path("x.g2o") + " --loss tukey", &out),
      2)
      << out;
  EXPECT_EQ(
      Run("--input " + Path("square.g2o") + " --output " + Path("x.g2o") + " --scale -1", &out), 2)
      << out;
  EXPECT_FALSE(fs::exists(Path("x.g2o")));
}

TEST_F(PosegraphCliTest, DataErrorsExitThreeAndLeaveNoOutput) {
  Write("bad.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0\n");
  std::string out;
  EXPECT_EQ(Run("--input " + Path("bad.g2o") + " --output " + Path("x.g2o"), &out), 3);
  EXPECT_NE(out.find("bad.g2o:3: EDGE_SE2 needs 11 fields"), std::string::npos) << out;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "one line: " << out;
  EXPECT_EQ(Run("--input " + Path("missing.g2o") + " --output " + Path("x.g2o"), &out), 3);
  Write("short_truth.txt", "0 0 0\n1 0 0\n");
  EXPECT_EQ(Run("--input " + Path("square.g2o") + " --output " + Path("x.g2o") +
                    " --ground-truth " + Path("short_truth.txt"),
                &out),
            3);
  EXPECT_NE(out.find("no ground truth for vertex id 2"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(Path("x.g2o")));
  for (const auto& entry : fs::directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

}  // namespace
}  // namespace wheelslam::backend
