// The pipeline library (pipeline/pipeline.h): the same files as `wheelslam run` from the API
// (batch and row by row, the solver module and the linked Smoother), solves.csv, the live poses
// while rows arrive, options from the config with overrides, and bad rows, options and calls
// rejected.
#include "pipeline/pipeline.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "backend/smoother.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/output_set.h"
#include "common/trajectory_io.h"
#include "pipeline/run_outputs.h"
#include "tests/common/option_table_probe.h"

namespace wheelslam::pipeline {
namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Tum(const common::Trajectory& t) {
  std::ostringstream out;
  common::WriteTum(out, t);
  return out.str();
}

// The linked back-end (wheelslam::backend), instead of the solver module.
std::unique_ptr<backend::SmootherInterface> LinkedSmoother(
    const backend::BackendOptions& options, const std::vector<common::DrRow>& rows, int num_rows,
    double heading, double distance_std_ratio, double heading_std) {
  return std::make_unique<backend::Smoother>(options, rows, num_rows, heading, distance_std_ratio,
                                             heading_std);
}

// One simulated drive (the default scenario, 2 laps) and `wheelslam run` on it, shared by the
// tests of this file.
class PipelineTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("wheelslam_pipeline_test_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const std::string exe = WHEELSLAM_EXE_PATH;
    ASSERT_EQ(Shell(exe + " simulate --scenario default --set plan.laps=2 --seed 4 --output " +
                    (*dir_ / "sim").string() + " >/dev/null 2>&1"),
              0);
    ASSERT_EQ(Shell(exe + " run --config " + WHEELSLAM_SOURCE_DIR + "/config/default.yaml --input " +
                    (*dir_ / "sim" / "dr.bin").string() + " --particles 30 --set backend.compute_covariance=true --quiet --output " +
                    (*dir_ / "run").string()),
              0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static PipelineOptions Options() {
    common::Config config;
    PipelineOptions options = LoadPipelineOptions(
        std::string(WHEELSLAM_SOURCE_DIR) + "/config/default.yaml",
        {"frontend.particles=30", "backend.compute_covariance=true",
         "input.path=" + (*dir_ / "sim" / "dr.bin").string()},
        &config);
    return options;
  }
  static fs::path* dir_;
};

fs::path* PipelineTest::dir_ = nullptr;

TEST_F(PipelineTest, WritesTheFilesOfWheelslamRun) {
  const PipelineOptions options = Options();
  const common::DrSequence dr = common::ReadDrFile(options.input.path);
  const PipelineResult result = RunPipeline(options, dr);  // the solver module
  ASSERT_TRUE(result.has_smoothed);
  {
    common::OutputSet out((*dir_ / "api").string(), "run");
    WriteRunOutputs(result, dr.rows, &out);
    out.Write("summary.json", "{}\n");
    out.Commit();
  }
  int compared = 0;
  for (const auto& entry : fs::directory_iterator(*dir_ / "api")) {
    const std::string name = entry.path().filename().string();
    if (name == "summary.json") continue;
    EXPECT_EQ(Slurp(entry.path()), Slurp(*dir_ / "run" / name)) << name;
    ++compared;
  }
  EXPECT_EQ(compared, 11);  // 4 TUM, trajectories, loops, constraints, revisits, covariance,
                            // terrain, map rows
  EXPECT_GT(result.closures.size(), 10u);
  EXPECT_GT(result.solves.size(), 10u);
}

// The largest array anywhere in a JSON value (0 for none).
size_t LargestArray(const nlohmann::json& j) {
  size_t largest = j.is_array() ? j.size() : 0;
  if (j.is_structured()) {
    for (const nlohmann::json& v : j) largest = std::max(largest, LargestArray(v));
  }
  return largest;
}

// solves.csv of `wheelslam run`: its header and one line per back-end solve, the API's solves in
// order; summary.json keeps their totals and no long array (the per-solve lines are not its).
// Without the back-end there is no solves.csv (nor revisits.csv).
TEST_F(PipelineTest, SolvesCsvHasOneLinePerSolve) {
  const PipelineOptions options = Options();
  const common::DrSequence dr = common::ReadDrFile(options.input.path);
  const PipelineResult result = RunPipeline(options, dr);
  ASSERT_GT(result.solves.size(), 100u);  // more than a summary's array may hold
  std::istringstream csv(Slurp(*dir_ / "run" / "solves.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "row,final,seconds,iterations,converged,nodes,window,loops,loop_factors,rejected");
  size_t n = 0;
  int iterations = 0;
  for (; std::getline(csv, line); ++n) {
    ASSERT_LT(n, result.solves.size()) << line;
    const backend::SolveReport& r = result.solves[n];
    int row, final, its, converged, nodes, window, loops, factors, rejected;
    double seconds;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%d,%d,%d,%d,%d,%d,%d", &row, &final, &seconds,
                          &its, &converged, &nodes, &window, &loops, &factors, &rejected),
              10)
        << line;
    EXPECT_EQ(row, r.row) << line;
    EXPECT_EQ(final, r.final ? 1 : 0) << line;
    EXPECT_GE(seconds, 0.0) << line;
    EXPECT_EQ(its, r.iterations) << line;
    EXPECT_EQ(converged, r.converged ? 1 : 0) << line;
    EXPECT_EQ(nodes, r.num_nodes) << line;
    EXPECT_EQ(window, r.num_free_nodes) << line;
    EXPECT_LE(window, nodes) << line;
    EXPECT_EQ(loops, r.num_loops) << line;
    EXPECT_EQ(factors, r.num_loop_factors) << line;
    EXPECT_EQ(rejected, r.num_rejected) << line;
    iterations += its;
  }
  EXPECT_EQ(n, result.solves.size());
  EXPECT_TRUE(result.solves.back().final);
  const nlohmann::json summary = nlohmann::json::parse(Slurp(*dir_ / "run" / "summary.json"));
  EXPECT_EQ(summary["backend"]["solves"], n);
  EXPECT_EQ(summary["backend"]["iterations"], iterations);
  EXPECT_LE(LargestArray(summary), 100u);
  EXPECT_FALSE(summary["backend"].contains("solve_seconds"));

  const fs::path front = *dir_ / "front";
  ASSERT_EQ(Shell(std::string(WHEELSLAM_EXE_PATH) + " run --config " + WHEELSLAM_SOURCE_DIR +
                  "/config/default.yaml --input " + options.input.path +
                  " --particles 30 --set backend.enabled=false --quiet --output " +
                  front.string()),
            0);
  EXPECT_TRUE(fs::exists(front / "loops.csv"));
  EXPECT_FALSE(fs::exists(front / "solves.csv"));
  EXPECT_FALSE(fs::exists(front / "revisits.csv"));
  // revisits.csv beside them: one line per revisit, whose closures are loops.csv's.
  std::istringstream revisits(Slurp(*dir_ / "run" / "revisits.csv"));
  std::getline(revisits, line);
  EXPECT_EQ(line.rfind("revisit,first_row,last_row,", 0), 0u) << line;
  size_t lines = 0;
  int closures = 0;
  for (; std::getline(revisits, line); ++lines) {
    ASSERT_LT(lines, result.revisit_reports.size()) << line;
    const backend::RevisitReport& r = result.revisit_reports[lines];
    EXPECT_EQ(line.rfind(std::to_string(r.revisit) + "," + std::to_string(r.first_row) + ",", 0),
              0u) << line;
    EXPECT_EQ(line.substr(line.size() - r.status.size() - r.reason.size() - 1),
              r.status + "," + r.reason) << line;
    closures += r.num_closures;
  }
  EXPECT_EQ(lines, result.revisit_reports.size());
  EXPECT_GT(lines, 0u);
  EXPECT_EQ(static_cast<size_t>(closures), result.closure_reports.size());
}

TEST_F(PipelineTest, RowByRowEqualsTheBatchAndTheLinkedBackend) {
  const PipelineOptions options = Options();
  const common::DrSequence dr = common::ReadDrFile(options.input.path);
  const PipelineResult batch = RunPipeline(options, dr);
  Pipeline pipeline(options, dr.source, LinkedSmoother);  // no ExpectRows: rows as they come
  std::vector<common::Pose2> live_smoothed, live_dr;
  for (const common::DrRow& row : dr.rows) {
    pipeline.AddRow(row);
    EXPECT_EQ(pipeline.rows(), static_cast<int>(live_dr.size()) + 1);
    live_smoothed.push_back(pipeline.SmoothedPose());
    live_dr.push_back(pipeline.DeadReckoningPose());
  }
  EXPECT_FALSE(pipeline.BestLineageClosures().empty());
  const PipelineResult streamed = pipeline.Finish();
  EXPECT_EQ(Tum(streamed.filter), Tum(batch.filter));
  EXPECT_EQ(Tum(streamed.best), Tum(batch.best));
  EXPECT_EQ(Tum(streamed.dead_reckoning), Tum(batch.dead_reckoning));
  EXPECT_EQ(Tum(streamed.smoothed), Tum(batch.smoothed));
  EXPECT_EQ(streamed.closures.size(), batch.closures.size());
  EXPECT_EQ(streamed.solves.size(), batch.solves.size());
  EXPECT_EQ(streamed.stats.resamplings, batch.stats.resamplings);
  // The live dead reckoning is the final one; the live smoothed pose is the dead reckoning
  // until the first solve and differs from it after.
  ASSERT_EQ(live_dr.size(), batch.dead_reckoning.size());
  for (size_t i = 0; i < live_dr.size(); ++i) {
    ASSERT_EQ(std::memcmp(&live_dr[i], &batch.dead_reckoning.poses[i], sizeof live_dr[i]), 0);
  }
  const int first_solve = batch.solves.front().row;
  EXPECT_EQ(std::memcmp(&live_smoothed[first_solve - 1], &live_dr[first_solve - 1],
                        sizeof live_dr[0]),
            0);
  EXPECT_NE(std::memcmp(&live_smoothed.back(), &live_dr.back(), sizeof live_dr[0]), 0);
}

// input.initial_pose's stds are north's and east's whatever the start's heading (51 deg here):
// the smoother's start prior is in the start's own frame (pipeline.cc's StartPrior turns them).
// The drive in its own run's map from a start 2 m north and 2 m east of its true one, north
// known to 1 cm and east to 5 m: its smoothed start keeps its north, and its east moves.
TEST_F(PipelineTest, AStartPriorsStdsAreNorthAndEastWhateverItsHeading) {
  PipelineOptions options = Options();
  options.input.prior_maps = {(*dir_ / "run").string()};
  frontend::StartOptions& start = options.frontend.start;
  start.north_m = 2.0;
  start.east_m = 2.0;
  start.north_std_m = 0.01;
  start.east_std_m = 5.0;
  const common::DrSequence dr = common::ReadDrFile(options.input.path);
  ASSERT_GT(std::abs(std::sin(2.0 * dr.rows[0].heading_increment)), 0.5)
      << "a heading off the axes";
  const common::Pose2 smoothed = RunPipeline(options, dr).smoothed.poses[0];
  // Measured: north 1.998 m, east 2 -> 0.06 m; without the turn into the start's frame north
  // 1.42 m and east 2.46 m.
  EXPECT_NEAR(smoothed.north, 2.0, 0.05) << smoothed.east;
  EXPECT_LT(smoothed.east, 1.5) << smoothed.north;
}

TEST_F(PipelineTest, FrontEndOnlyAndRowLimits) {
  PipelineOptions options = Options();
  options.backend.enabled = false;
  options.input.max_rows = 500;
  const common::DrSequence dr = common::ReadDrFile(options.input.path);
  const PipelineResult result = RunPipeline(options, dr);
  EXPECT_FALSE(result.has_smoothed);
  EXPECT_TRUE(result.smoothed.poses.empty());
  EXPECT_EQ(result.filter.size(), 500u);
  EXPECT_EQ(result.best.size(), 500u);
  EXPECT_EQ(result.dead_reckoning.size(), 500u);
  options.input.max_rows = 0;
  options.input.data_fraction = 0.25;
  EXPECT_EQ(RowsToProcess(options.input, 1001), 250);
}

TEST(PipelineOptionsTest, ConfigKeysAndOverrides) {
  const std::string config = std::string(WHEELSLAM_SOURCE_DIR) + "/config/default.yaml";
  common::Config effective;
  const PipelineOptions o = LoadPipelineOptions(
      config, {"frontend.particles=7", "frontend.map.cell_size_m=2.0", "backend.enabled=false"},
      &effective);
  EXPECT_EQ(o.frontend.particles, 7);
  EXPECT_EQ(o.frontend.cell_size_m, 2.0);
  EXPECT_FALSE(o.backend.enabled);
  EXPECT_TRUE(o.input.heading_from_file);
  EXPECT_NE(effective.EffectiveYaml().find("particles: 7"), std::string::npos);
  EXPECT_THROW(LoadPipelineOptions(config, {"frontend.no_such_key=1"}), common::ConfigError);
  EXPECT_THROW(LoadPipelineOptions(config, {"frontend.particles=0"}), common::ConfigError);
  EXPECT_THROW(LoadPipelineOptions(config, {"backend.robust.loss=square"}), common::ConfigError);
  try {
    LoadPipelineOptions(config, {"input.data_fraction=1.5"});
    FAIL() << "no error";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("input.data_fraction"), std::string::npos) << e.what();
  }
}

TEST(PipelineRowsTest, BadRowsAndCallsAreRejected) {
  PipelineOptions options;
  options.backend.enabled = false;
  {
    Pipeline p(options, "live");
    p.AddRow({0.0, 0.0, 0.3, 0.0});
    p.AddRow({1.0, 0.5, 0.0, 0.01});
    try {
      p.AddRow({0.5, 0.5, 0.0, 0.01});
      FAIL() << "time going backwards accepted";
    } catch (const common::DataError& e) {
      EXPECT_NE(std::string(e.what()).find("live: row 2: time goes backwards"), std::string::npos)
          << e.what();
    }
    EXPECT_THROW(p.AddRow({2.0, -0.5, 0.0, 0.0}), common::DataError);
    EXPECT_THROW(p.AddRow({2.0, 0.5, std::nan(""), 0.0}), common::DataError);
    try {
      p.AddRow({2.0, 1e10, 0.0, 0.0});
      FAIL() << "a row beyond the map's extent accepted";
    } catch (const common::DataError& e) {
      EXPECT_NE(std::string(e.what()).find("live: row 2: 1e+10 m travelled leaves the map's extent"),
                std::string::npos)
          << e.what();
    }
    EXPECT_EQ(p.rows(), 2);  // the bad rows were not taken
    p.AddRow({2.0, 0.5, 0.0, 0.0});
    const PipelineResult r = p.Finish();
    EXPECT_EQ(r.filter.size(), 3u);
    EXPECT_EQ(r.dead_reckoning.poses[2].north, 1.0);  // initial heading 0: row 0's is not used
    EXPECT_EQ(r.dead_reckoning.poses[2].east, 0.0);
    EXPECT_THROW(p.AddRow({3.0, 0.5, 0.0, 0.0}), std::logic_error);
    EXPECT_THROW(p.Finish(), std::logic_error);
  }
  {
    PipelineOptions from_file = options;  // input.initial_heading_deg: file
    from_file.input.heading_from_file = true;
    Pipeline p(from_file, "live");
    p.AddRow({0.0, 0.0, 0.3, 0.0});
    p.AddRow({1.0, 0.5, 0.0, 0.01});
    EXPECT_NEAR(p.DeadReckoningPose().north, 0.5 * std::cos(0.3), 1e-15);
    EXPECT_NEAR(p.DeadReckoningPose().east, 0.5 * std::sin(0.3), 1e-15);
    EXPECT_EQ(p.SmoothedPose().north, p.DeadReckoningPose().north);  // no back-end
    EXPECT_NEAR(p.Finish().filter.poses[1].heading, 0.3, 0.01);
  }
  {
    Pipeline p(options, "live");
    EXPECT_THROW(p.FilterPose(), std::logic_error);
    p.AddRow({0.0, 0.0, 0.0, 0.0});
    EXPECT_THROW(p.Finish(), common::DataError);  // one row
  }
  options.frontend.particles = 0;
  EXPECT_THROW(Pipeline p(options), common::ConfigError);
}

}  // namespace
}  // namespace wheelslam::pipeline

namespace wheelslam::pipeline {
namespace {

// config/default.yaml lists every key of the table with the table's default (the default of the
// options struct): the file is the reference a user copies.
TEST(FrontendKeysTest, DefaultYamlListsEveryKeyWithItsDefault) {
  common::Config file =
      common::Config::FromFile(std::string(WHEELSLAM_SOURCE_DIR) + "/config/default.yaml");
  common::Config empty;
  PipelineOptions from_file, defaults;
  FrontendKeys().Read(file, &from_file);
  FrontendKeys().Read(empty, &defaults);
  int compared = 0;
  for (const common::OptionRow<PipelineOptions>& row : FrontendKeys().rows()) {
    if (row.optional) {
      EXPECT_FALSE(file.Has(row.path)) << row.path << " is an optional section";
      continue;
    }
    EXPECT_TRUE(file.Has(row.path)) << row.path << " missing from config/default.yaml";
    // The one difference by design: default.yaml takes the heading from the DR file (Wheel-INS
    // and `simulate` write it there); without the key it is 0.
    if (row.path == "input.initial_heading_deg") {
      EXPECT_EQ(testing::EffectiveAt(file, row.path), "file");
      EXPECT_EQ(testing::EffectiveAt(empty, row.path), "0");
      continue;
    }
    EXPECT_EQ(testing::EffectiveAt(file, row.path), testing::EffectiveAt(empty, row.path))
        << row.path;
    ++compared;
  }
  EXPECT_GE(compared, 21);
}

TEST(FrontendKeysTest, ValidateAgreesWithTheTable) {
  // frontend.seed is a uint64_t: Validate cannot see a negative one (the table rejects it).
  testing::ExpectValidateRejectsOutsideEveryRange<PipelineOptions>(
      FrontendKeys(), PipelineOptions(), [](const PipelineOptions& o) { o.frontend.Validate(); },
      "frontend.", {"frontend.seed"});
}

TEST(FrontendKeysTest, MessagesNameTheFileTheKeyAndTheRule) {
  const auto message = [](const std::string& yaml) {
    common::Config config = common::Config::FromString(yaml, "bad.yaml");
    PipelineOptions o;
    return testing::ConfigErrorOf([&] { ReadFrontendKeys(config, &o); });
  };
  EXPECT_EQ(message("frontend: {particles: 0}\n"),
            "bad.yaml: key frontend.particles = 0: must be in [1, 10000000]");
  EXPECT_EQ(message("frontend: {motion: {heading_increment_std_deg: 200}}\n"),
            "bad.yaml: key frontend.motion.heading_increment_std_deg = 200: must be in [0, 180)");
  EXPECT_EQ(message("frontend: {threads: 9}\n"),
            "bad.yaml: key frontend.threads = 9: must be in [0, 4] (0: one per core)");
  EXPECT_EQ(message("input: {max_rows: -1}\n"),
            "bad.yaml: key input.max_rows = -1: must be >= 0 (0: no limit)");
  EXPECT_EQ(message("frontend: {loop: {min_count_above: 5}}\n"),
            "bad.yaml: key frontend.loop.min_count_above = 5: must be in [0, window) (accepted "
            "when the count is strictly greater)");
  EXPECT_EQ(message("frontend: {weight_update: best}\n"),
            "bad.yaml: key frontend.weight_update: expected 'reference' or 'paper', got 'best'");
  EXPECT_EQ(message("input: {spacing: loose}\n"),
            "bad.yaml: key input.spacing: expected 'check' (rows must be 0.5 m apart) or "
            "'resample', got 'loose'");
  EXPECT_EQ(message("input: {initial_heading_deg: north}\n"),
            "bad.yaml: key input.initial_heading_deg: expected a number or 'file', got 'north'");
}

}  // namespace
}  // namespace wheelslam::pipeline
