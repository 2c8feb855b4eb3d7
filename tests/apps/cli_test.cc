// `wheelslam run` end to end: the golden comparison through the files of interfaces.md, identical
// output for the same seed, every shipped config loads, and every kind of bad input gets one clear
// line naming the file and row or key, exit 2 or 3, and no output left behind.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "tests/common/read_csv.h"

#include "common/dr_io.h"
#include "common/geodetic.h"

namespace wheelslam {
namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string err;
};

Result RunCli(const std::string& args) {
  const fs::path err_file = fs::temp_directory_path() / ("wheelslam_cli_err_" + std::to_string(::getpid()));
  const std::string command =
      std::string(WHEELSLAM_EXE_PATH) + " " + args + " 2>" + err_file.string() + " >/dev/null";
  const int status = std::system(command.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  fs::remove(err_file);
  return r;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("wheelslam_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // A valid synthetic DR file: 3 laps of a 100 m square.
    std::vector<common::DrRow> rows;
    double t = 10.0;
    rows.push_back({t, 0.0, 0.2, -0.02});
    for (int i = 1; i < 600; ++i) {
      t += 0.1;
      const bool corner = (i % 50) < 3;
      rows.push_back({t, 0.5, corner ? 0.5236 : 0.0, -0.02 + 0.005 * std::sin(i * 0.37)});
    }
    good_rows_ = rows;
    Write("good.bin", common::EncodeDrBinary(rows));
    Write("config.yaml", "input:\n  path: good.bin\n  initial_heading_deg: file\nfrontend:\n  particles: 10\n");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& content) {
    std::ofstream(dir_ / name, std::ios::binary) << content;
    return (dir_ / name).string();
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  // Bad input: the given exit code, one line naming `fragment`, no output folder.
  void ExpectRejected(const std::string& args, int code, const std::string& fragment) {
    const fs::path out = dir_ / "out";
    const Result r = RunCli(args + " --output " + out.string());
    EXPECT_EQ(r.exit_code, code) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(fragment), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << args << ": output left behind";
  }
  std::string Run(const std::string& input) const {
    return "run --quiet --config " + Path("config.yaml") + " --input " + input;
  }

  fs::path dir_;
  std::vector<common::DrRow> good_rows_;
};

TEST_F(CliTest, SolverModuleIsLoadedOnlyWhenTheBackEndRuns) {
  // The program alone, without libwheelslam_solver.so beside it: front-end runs work, back-end
  // runs fail with one line naming the module, and leave nothing behind.
  const fs::path lone = dir_ / "lone";
  fs::create_directories(lone);
  fs::copy_file(WHEELSLAM_EXE_PATH, lone / "wheelslam");
  auto run = [&](const std::string& args) {
    const std::string command = (lone / "wheelslam").string() + " " + args + " 2>" +
                                Path("lone_err") + " >/dev/null";
    const int status = std::system(command.c_str());
    return std::make_pair(WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(Path("lone_err")));
  };
  const auto front = run(Run(Path("good.bin")) + " --set backend.enabled=false --output " +
                         Path("front"));
  EXPECT_EQ(front.first, 0) << front.second;
  EXPECT_TRUE(fs::exists(dir_ / "front" / "trajectory_filter.tum"));
  const auto back = run(Run(Path("good.bin")) + " --set backend.enabled=true --output " +
                        Path("back"));
  EXPECT_EQ(back.first, 1) << back.second;
  EXPECT_NE(back.second.find("libwheelslam_solver.so"), std::string::npos) << back.second;
  EXPECT_EQ(std::count(back.second.begin(), back.second.end(), '\n'), 1) << back.second;
  EXPECT_FALSE(fs::exists(dir_ / "back"));
  // Beside the built program, the same run smooths.
  const Result built = RunCli(Run(Path("good.bin")) + " --set backend.enabled=true --output " +
                              Path("built"));
  EXPECT_EQ(built.exit_code, 0) << built.err;
  EXPECT_TRUE(fs::exists(dir_ / "built" / "trajectory_smoothed.tum"));
}

TEST_F(CliTest, GoodRunWritesEveryOutputAndSameSeedSameBytes) {
  const Result a = RunCli(Run(Path("good.bin")) + " --seed 4 --trace --output " + Path("a"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const Result b = RunCli(Run(Path("good.bin")) + " --seed 4 --trace --output " + Path("b"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  const Result c = RunCli(Run(Path("good.bin")) + " --seed 5 --output " + Path("c"));
  ASSERT_EQ(c.exit_code, 0) << c.err;
  for (const char* f : {"trajectory_dr.tum", "trajectory_filter.tum", "trajectory_best.tum",
                        "trajectories.csv", "loops.csv", "loop_evaluations.csv",
                        "terrain_map.csv", "summary.json", "config_effective.yaml"}) {
    ASSERT_TRUE(fs::exists(dir_ / "a" / f)) << f;
    if (std::string(f) != "summary.json") {
      EXPECT_EQ(Slurp(dir_ / "a" / f), Slurp(dir_ / "b" / f)) << f;
    }
  }
  EXPECT_NE(Slurp(dir_ / "a" / "trajectory_filter.tum"), Slurp(dir_ / "c" / "trajectory_filter.tum"));
  // The effective config reproduces the run.
  const Result d = RunCli("run --quiet --config " + Path("a/config_effective.yaml") + " --trace --output " + Path("d"));
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(Slurp(dir_ / "a" / "trajectories.csv"), Slurp(dir_ / "d" / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "a" / "trajectory_smoothed.tum") &&
               Slurp(dir_ / "a" / "config_effective.yaml").find("enabled: false") != std::string::npos);
}

TEST_F(CliTest, BadDataIsExitThreeWithFileAndRow) {
  std::string bytes = common::EncodeDrBinary(good_rows_);
  ExpectRejected(Run(Write("trunc.bin", bytes.substr(0, bytes.size() - 9))), 3, "trunc.bin");
  auto rows = good_rows_;
  rows[7].roll = std::numeric_limits<double>::quiet_NaN();
  ExpectRejected(Run(Write("nan.bin", common::EncodeDrBinary(rows))), 3, "row 7");
  rows = good_rows_;
  rows[9].distance = std::numeric_limits<double>::infinity();
  ExpectRejected(Run(Write("inf.bin", common::EncodeDrBinary(rows))), 3, "row 9");
  rows = good_rows_;
  rows[20].time = 1.0;
  ExpectRejected(Run(Write("back.bin", common::EncodeDrBinary(rows))), 3, "row 20: time goes backwards");
  rows = good_rows_;
  rows[30].distance = -0.5;
  ExpectRejected(Run(Write("neg.bin", common::EncodeDrBinary(rows))), 3, "row 30: negative distance");
  rows = good_rows_;
  rows[40].heading_increment = 7.0;
  ExpectRejected(Run(Write("turn.bin", common::EncodeDrBinary(rows))), 3, "row 40: heading increment");
  ExpectRejected(Run(Write("three.csv", "time,d,dphi,roll\n0,0,0.2\n0.1,0.5,0\n")), 3, "expected 4 columns");
  ExpectRejected(Run(Write("word.csv", "time,d,dphi,roll\n0,0,0.2,0\n0.1,0.5,x,0\n")), 3, "'x' is not a number");
  ExpectRejected(Run(Write("bare.csv", "0,0,0.2,0\n0.1,0.5,0,0\n")), 3, "bare.csv: line 1 (row 0): no header line");
  ExpectRejected(Run(Write("nodphi.csv", "time,d,speed,roll\n0,0,0.2,0\n0.1,0.5,0,0\n")), 3,
                 "nodphi.csv: line 1 (header): no heading_increment column");
  ExpectRejected(Run(Write("empty.bin", "")), 3, "empty");
  ExpectRejected(Run(Path("missing.bin")), 3, "missing.bin");
}

// A run folder is a map (map_rows.csv): a later drive starts in it with --prior-map, its rows
// below 0 the map's; a folder that is not one, or a map_rows.csv truncated, of a wrong column
// count, with a NaN or with time going backwards, is exit 3 naming the file and line.
TEST_F(CliTest, ARunFolderIsAPriorMapAndABadOneIsExitThree) {
  ASSERT_EQ(RunCli(Run(Path("good.bin")) + " --output " + Path("map")).exit_code, 0);
  const std::string map_rows = Slurp(Path("map/map_rows.csv"));
  ASSERT_EQ(std::count(map_rows.begin(), map_rows.end(), '\n'), 601);  // header and 600 rows
  const std::string filter_only = " --set backend.enabled=false";
  for (const std::string& backend : {filter_only, std::string()}) {
    const Result located = RunCli(Run(Path("good.bin")) + backend + " --prior-map " +
                                  Path("map") + " --output " + Path("later"));
    ASSERT_EQ(located.exit_code, 0) << located.err;
    const std::vector<std::vector<std::string>> loops =
        wheelslam::testing::ReadCsv(Path("later/loops.csv"));
    ASSERT_FALSE(loops.empty());
    int against_map = 0;
    for (const auto& line : loops) against_map += std::stoi(line[2]) < 0 ? 1 : 0;
    EXPECT_GT(against_map, 0) << "no closure against the map" << backend;
    EXPECT_NE(Slurp(Path("later/config_effective.yaml")).find(Path("map")), std::string::npos);
    // The drive's own rows: as many as its DR file's.
    const std::string smoothed = Slurp(Path("later/trajectories.csv"));
    EXPECT_EQ(std::count(smoothed.begin(), smoothed.end(), '\n'), 601);
    fs::remove_all(Path("later"));
  }
  const auto bad_map = [&](const std::string& name, const std::string& rows) {
    fs::create_directories(dir_ / name);
    Write(name + "/map_rows.csv", rows);
    return Run(Path("good.bin")) + filter_only + " --prior-map " + Path(name);
  };
  const size_t line2 = map_rows.find('\n') + 1, line3 = map_rows.find('\n', line2) + 1;
  const std::string header_and_one = map_rows.substr(0, line3);
  ExpectRejected(bad_map("cut", map_rows.substr(0, map_rows.size() - 5)), 3,
                 "cut/map_rows.csv: line 601: truncated");
  ExpectRejected(bad_map("cols", header_and_one + "1,10.1,0.5,0,-0.02,1,2\n"), 3,
                 "cols/map_rows.csv: line 3: expected 8 columns");
  ExpectRejected(bad_map("nan", header_and_one + "1,10.1,0.5,0,nan,1,2,0\n"), 3,
                 "nan/map_rows.csv: line 3: column 5 is not a finite number");
  ExpectRejected(bad_map("back", header_and_one + "1,5,0.5,0,-0.02,1,2,0\n"), 3,
                 "back/map_rows.csv: line 3: time 5.000000 s goes backwards");
  ExpectRejected(bad_map("order", header_and_one + "2,10.1,0.5,0,-0.02,1,2,0\n"), 3,
                 "order/map_rows.csv: line 3: row 2 where row 1 was expected");
  ExpectRejected(bad_map("far", header_and_one + "1,10.1,0.5,0,-0.02,1e10,2,0\n"), 3,
                 "far/map_rows.csv: line 3: north/east beyond");
  // Within the reader's bounds but beyond the cells' range at a tiny cell size: still exit 3.
  ExpectRejected(bad_map("cells", header_and_one + "1,10.1,0.5,0,-0.02,9e6,2,0\n") +
                     " --set frontend.map.cell_size_m=0.001",
                 3, "input.prior_maps: a map pose beyond the map's range of cells");
  ExpectRejected(Run(Path("good.bin")) + filter_only + " --prior-map " + Path("missing"), 3,
                 "missing: not a folder");
  ExpectRejected(Run(Path("good.bin")) + filter_only + " --prior-map " + dir_.string(), 3,
                 "map_rows.csv: missing");
  ExpectRejected(Run(Path("good.bin")) + filter_only + " --set input.initial_pose.north_std_m=-1",
                 2, "input.initial_pose.north_std_m");
}

// --joint: the map's drive is smoothed again with the later drive; the new map goes to
// joint_map/1 (a map folder of its own: loadable again, the chain resolved by the drives' DR
// rows, wherever their folders are), the map folder is only read; a map without its closures or
// config, or with a bad loops.csv, is exit 3; --joint without a map or the back-end, and one drive
// given twice, exit 2; closures of a map against a map not given before it are left out, said.
TEST_F(CliTest, AJointRunWritesTheNewMapAndABadMapHistoryIsExitThree) {
  // Later drives: the same road, their own rows (later times).
  for (const auto& [name, dt] : {std::pair<const char*, double>{"later.bin", 1000.0},
                                 std::pair<const char*, double>{"third.bin", 2000.0}}) {
    std::vector<common::DrRow> rows = good_rows_;
    for (common::DrRow& r : rows) r.time += dt;
    Write(name, common::EncodeDrBinary(rows));
  }
  ASSERT_EQ(RunCli(Run(Path("good.bin")) + " --output " + Path("map")).exit_code, 0);
  const std::string map_rows = Slurp(Path("map/map_rows.csv"));
  const Result joint = RunCli(Run(Path("later.bin")) + " --joint --prior-map " + Path("map") +
                              " --output " + Path("joint"));
  ASSERT_EQ(joint.exit_code, 0) << joint.err;
  EXPECT_EQ(Slurp(Path("map/map_rows.csv")), map_rows);
  const std::string new_map = Slurp(Path("joint/joint_map/1/map_rows.csv"));
  EXPECT_EQ(std::count(new_map.begin(), new_map.end(), '\n'), 601);
  EXPECT_NE(new_map, map_rows);  // the map moved with the drive's closures
  // Its DR columns are the map's, byte for byte: only the poses are new.
  const auto dr_columns = [](const std::string& csv) {
    std::string out;
    std::istringstream in(csv);
    for (std::string line; std::getline(in, line);) {
      size_t cut = 0;
      for (int comma = 0; comma < 5 && cut != std::string::npos; ++comma) {
        cut = line.find(',', cut + 1);
      }
      out += line.substr(0, cut) + "\n";
    }
    return out;
  };
  EXPECT_EQ(dr_columns(new_map), dr_columns(map_rows));
  EXPECT_EQ(Slurp(Path("joint/joint_map/1/loops.csv")), Slurp(Path("map/loops.csv")));
  EXPECT_NE(Slurp(Path("joint/config_effective.yaml")).find("joint_prior_maps: true"),
            std::string::npos);
  // The new map is a map again, jointly too: a third drive in joint_map/1 and joint/, whose map
  // (map/, moved away) is joint_map/1 by its DR rows (prior_maps.csv).
  fs::rename(dir_ / "map", dir_ / "map_moved");
  const Result again =
      RunCli(Run(Path("third.bin")) + " --joint --prior-map " + Path("joint/joint_map/1") +
             " --prior-map " + Path("joint") + " --output " + Path("again"));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.err, "");  // none of joint/'s closures against its map left out
  EXPECT_NE(Slurp(Path("again/summary.json")).find("\"map_closures_left_out\": 0"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "again" / "joint_map" / "2" / "map_rows.csv"));
  const std::string again_map =
      fs::absolute(dir_ / "again" / "joint_map" / "1").lexically_normal().string();
  EXPECT_NE(Slurp(Path("again/joint_map/2/config_effective.yaml")).find(again_map),
            std::string::npos);
  EXPECT_NE(Slurp(Path("again/joint_map/2/prior_maps.csv")).find("1," + again_map + ",600,"),
            std::string::npos);
  fs::rename(dir_ / "map_moved", dir_ / "map");
  // The maps in the other order: joint/'s closures against map/ have no map before them.
  const Result reversed = RunCli(Run(Path("third.bin")) + " --joint --prior-map " + Path("joint") +
                                 " --prior-map " + Path("map") + " --output " + Path("reversed"));
  ASSERT_EQ(reversed.exit_code, 0) << reversed.err;
  EXPECT_NE(reversed.err.find("left out of the joint solve"), std::string::npos) << reversed.err;
  ExpectRejected(Run(Path("third.bin")) + " --prior-map " + Path("map") + " --prior-map " +
                     Path("joint/joint_map/1"),
                 2, "hold the same drive");
  ExpectRejected(Run(Path("good.bin")) + " --joint", 2, "input.joint_prior_maps");
  ExpectRejected(Run(Path("good.bin")) + " --joint --set backend.enabled=false --prior-map " +
                     Path("map"),
                 2, "input.joint_prior_maps");
  const auto bad_history = [&](const std::string& name, const std::string& loops) {
    fs::create_directories(dir_ / name);
    fs::copy_file(dir_ / "map" / "map_rows.csv", dir_ / name / "map_rows.csv");
    fs::copy_file(dir_ / "map" / "config_effective.yaml", dir_ / name / "config_effective.yaml");
    if (!loops.empty()) Write(name + "/loops.csv", loops);
    return Run(Path("good.bin")) + " --joint --prior-map " + Path(name);
  };
  const std::string loops = Slurp(Path("joint/loops.csv"));  // with closures (the map's own: none)
  ASSERT_GT(std::count(loops.begin(), loops.end(), '\n'), 10);
  const std::string loops_header = loops.substr(0, loops.find('\n') + 1);
  ExpectRejected(bad_history("no_loops", ""), 3, "no_loops/loops.csv: missing");
  ExpectRejected(bad_history("cut_loops", loops.substr(0, loops.size() - 3)), 3,
                 "cut_loops/loops.csv: line");
  ExpectRejected(bad_history("nan_loops", loops_header + "5,1.0,nan,0.5,0.6,3" +
                                              std::string(std::count(loops_header.begin(),
                                                                     loops_header.end(), ',') - 5,
                                                          ',') +
                                              "\n"),
                 3, "nan_loops/loops.csv: line 2: column matched_row");
  ExpectRejected(bad_history("no_column", "row,time\n1,2\n"), 3,
                 "no_column/loops.csv: line 1: no column matched_row");
  fs::remove(dir_ / "no_column" / "config_effective.yaml");
  Write("no_column/loops.csv", loops);
  ExpectRejected(Run(Path("good.bin")) + " --joint --prior-map " + Path("no_column"), 3,
                 "no_column/config_effective.yaml: missing");
}

// input.origin in a geo-referenced map: the drive starts where its origin lies in the map's
// frame (its heading turned by the two frames' north axes), and its KML is placed by the map's
// origin, so its start is its own origin on the earth; initial_pose's place with it, or a map
// without an origin, is exit 2.
TEST_F(CliTest, AGeoReferencedDriveStartsAtItsOriginInAGeoReferencedMap) {
  const common::GeoOrigin map_origin{30.5, 114.3, 20.0, 0.0};
  const std::string map_sets = " --set input.origin.latitude_deg=30.5"
                               " --set input.origin.longitude_deg=114.3"
                               " --set input.origin.height_m=20";
  ASSERT_EQ(RunCli(Run(Path("good.bin")) + map_sets + " --output " + Path("geomap")).exit_code, 0);
  ASSERT_EQ(RunCli(Run(Path("good.bin")) + " --output " + Path("plainmap")).exit_code, 0);
  std::vector<common::DrRow> later = good_rows_;
  for (common::DrRow& r : later) r.time += 1000.0;
  Write("geolater.bin", common::EncodeDrBinary(later));
  // The later drive's origin 12 m north and 5 m east of the map's, its north axis turned 10 deg.
  const common::Geodetic at = common::LocalTangentPlane(map_origin).FromLocal(12.0, 5.0);
  char sets[400];
  std::snprintf(sets, sizeof sets,
                " --set input.origin.latitude_deg=%.12f --set input.origin.longitude_deg=%.12f"
                " --set input.origin.height_m=%.6f --set input.origin.heading_deg=10",
                at.latitude_deg, at.longitude_deg, at.height_m);
  const std::string stds = " --set input.initial_pose.north_std_m=1"
                           " --set input.initial_pose.east_std_m=1";
  const Result run = RunCli(Run(Path("geolater.bin")) + sets + stds + " --prior-map " +
                            Path("geomap") + " --output " + Path("geolater"));
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::vector<std::vector<std::string>> rows =
      wheelslam::testing::ReadCsv(Path("geolater/trajectories.csv"));
  ASSERT_FALSE(rows.empty());
  EXPECT_NEAR(std::stod(rows[0][2]), 12.0, 1e-6);  // dr_north of row 0
  EXPECT_NEAR(std::stod(rows[0][3]), 5.0, 1e-6);   // dr_east
  // The heading: row 0's heading column (the frame's own) plus 10 deg.
  EXPECT_NEAR(std::remainder(std::stod(rows[0][4]) - good_rows_[0].heading_increment -
                                 10.0 * M_PI / 180.0,
                             2.0 * M_PI),
              0.0, 1e-9);
  // Its KML places its start at its own origin.
  char origin_text[64];
  std::snprintf(origin_text, sizeof origin_text, "%.6f,%.6f", at.longitude_deg, at.latitude_deg);
  const std::string kml = Slurp(Path("geolater/trajectories.kml"));
  EXPECT_NE(kml.find(std::string(origin_text).substr(0, 9)), std::string::npos) << origin_text;
  // As a map drive of a joint solve, its start prior is its run's (read from its origin).
  for (common::DrRow& r : later) r.time += 1000.0;
  Write("geothird.bin", common::EncodeDrBinary(later));
  const Result joint = RunCli(Run(Path("geothird.bin")) + " --joint --prior-map " +
                              Path("geomap") + " --prior-map " + Path("geolater") + " --output " +
                              Path("geojoint"));
  ASSERT_EQ(joint.exit_code, 0) << joint.err;
  const std::vector<std::vector<std::string>> second =
      wheelslam::testing::ReadCsv(Path("geojoint/joint_map/2/map_rows.csv"));
  ASSERT_FALSE(second.empty());
  EXPECT_NEAR(std::stod(second[0][5]), 12.0, 1.0);  // its start prior: 1 m
  EXPECT_NEAR(std::stod(second[0][6]), 5.0, 1.0);
  ExpectRejected(Run(Path("geolater.bin")) + sets + " --prior-map " + Path("geomap") +
                     " --set input.initial_pose.north_m=3",
                 2, "input.initial_pose.north_m");
  ExpectRejected(Run(Path("geolater.bin")) + sets + " --prior-map " + Path("plainmap"), 2,
                 "is not geo-referenced");
}

// Text DR files are read by their header names: swapped columns, another separator, a .tsv name,
// or no header with --columns give the same outputs as the binary file; rows 1 m apart are
// rejected with one line naming the row, or resampled on request.
TEST_F(CliTest, TextDrColumnsByNameAndRowSpacing) {
  auto text = [&](const std::string& header, char separator, bool swapped) {
    std::string out = header.empty() ? "" : header + "\n";
    char line[160];
    for (const common::DrRow& r : good_rows_) {
      if (swapped) {
        std::snprintf(line, sizeof line, "%.17g%c%.17g%c%.17g%c%.17g\n", r.roll, separator, r.time,
                      separator, r.heading_increment, separator, r.distance);
      } else {
        std::snprintf(line, sizeof line, "%.17g%c%.17g%c%.17g%c%.17g\n", r.time, separator,
                      r.distance, separator, r.heading_increment, separator, r.roll);
      }
      out += line;
    }
    return out;
  };
  const std::string args = " --seed 3 --set backend.enabled=false --output ";
  ASSERT_EQ(RunCli(Run(Path("good.bin")) + args + Path("bin")).exit_code, 0);
  const Result swapped =
      RunCli(Run(Write("swapped.csv", text("roll,time,dphi,distance", ',', true))) + args + Path("csv"));
  ASSERT_EQ(swapped.exit_code, 0) << swapped.err;
  const Result tsv =
      RunCli(Run(Write("dr.tsv", text("time\tdistance\theading_increment\troll", '\t', false))) + args +
             Path("tsv"));
  ASSERT_EQ(tsv.exit_code, 0) << tsv.err;
  const Result bare = RunCli(Run(Write("bare.txt", text("", ' ', true))) +
                             " --columns roll,time,dphi,distance" + args + Path("bare"));
  ASSERT_EQ(bare.exit_code, 0) << bare.err;
  for (const char* f : {"trajectories.csv", "trajectory_filter.tum", "loops.csv", "terrain_map.csv"}) {
    const std::string expected = Slurp(dir_ / "bin" / f);
    ASSERT_FALSE(expected.empty()) << f;
    EXPECT_EQ(Slurp(dir_ / "csv" / f), expected) << f;
    EXPECT_EQ(Slurp(dir_ / "tsv" / f), expected) << f;
    EXPECT_EQ(Slurp(dir_ / "bare" / f), expected) << f;
  }
  ExpectRejected(Run(Path("bare.txt")) + " --columns time,distance,dphi", 2, "key input.columns");
  // Rows every metre: rejected, or resampled to 0.5 m on request (twice the rows).
  std::vector<common::DrRow> metre = good_rows_;
  for (size_t i = 1; i < metre.size(); ++i) metre[i].distance = 1.0;
  Write("metre.bin", common::EncodeDrBinary(metre));
  ExpectRejected(Run(Path("metre.bin")), 3,
                 "metre.bin: row 1: distance increment 1 m; DR rows must be one every 0.5 m");
  ExpectRejected(Run(Path("metre.bin")) + " --set input.spacing=sometimes", 2, "key input.spacing");
  const Result resampled = RunCli(Run(Path("metre.bin")) + " --set input.spacing=resample" + args +
                                  Path("resampled"));
  ASSERT_EQ(resampled.exit_code, 0) << resampled.err;
  EXPECT_NE(Slurp(dir_ / "resampled" / "summary.json").find("\"rows_processed\": 1199"),
            std::string::npos);
}

TEST_F(CliTest, ResamplingTraceAndProgressTellTheTruth) {
  std::vector<common::DrRow> metre = good_rows_;
  for (size_t i = 1; i < metre.size(); ++i) metre[i].distance = 1.0;
  Write("metre.bin", common::EncodeDrBinary(metre));
  const std::string run = "run --config " + Path("config.yaml") + " --set backend.enabled=false ";
  const Result resampled = RunCli(run + "--input " + Path("metre.bin") +
                                  " --set input.spacing=resample --output " + Path("resampled"));
  ASSERT_EQ(resampled.exit_code, 0) << resampled.err;
  EXPECT_NE(resampled.err.find("wheelslam run: input.spacing resample: " + Path("metre.bin") +
                               ": 600 rows resampled to 1199 rows, one every 0.5 m of travel"),
            std::string::npos) << resampled.err;
  const std::string summary = Slurp(dir_ / "resampled" / "summary.json");
  EXPECT_NE(summary.find("\"rows_in_file\": 600,"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"rows_resampled\": 1199"), std::string::npos) << summary;
  // A file already 0.5 m apart: no word of resampling, no rows_resampled.
  const Result plain = RunCli(run + "--input " + Path("good.bin") + " --output " + Path("plain"));
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(plain.err.find("resample"), std::string::npos) << plain.err;
  EXPECT_EQ(Slurp(dir_ / "plain" / "summary.json").find("rows_resampled"), std::string::npos);
  // A short run: no back-end share of 0.0 s, no time left that means nothing.
  EXPECT_EQ(plain.err.find("of 0.0 s"), std::string::npos) << plain.err;
  EXPECT_EQ(plain.err.find("left"), std::string::npos) << plain.err;
  EXPECT_NE(plain.err.find("wheelslam run: 100% (row 600/600)\n"), std::string::npos)
      << plain.err;
  // --trace warns when it may pass 100 MB: 3000 particles x 600 rows x 60 bytes = 108 MB.
  const Result large = RunCli(run + "--input " + Path("good.bin") + " --particles 3000 --trace " +
                              "--output " + Path("large"));
  ASSERT_EQ(large.exit_code, 0) << large.err;
  EXPECT_NE(large.err.find("warning: --trace may write up to 108 MB to loop_evaluations.csv"),
            std::string::npos) << large.err;
  const Result small = RunCli(run + "--input " + Path("good.bin") + " --trace --output " +
                              Path("small"));
  EXPECT_EQ(small.err.find("--trace may write"), std::string::npos) << small.err;
}

TEST_F(CliTest, CommandLinePaperCuts) {
  // run without --config: every key's default (frontend.particles 100).
  const Result defaults = RunCli("run --quiet --input " + Path("good.bin") + " --output " +
                                 Path("defaults") + " --set backend.enabled=false");
  ASSERT_EQ(defaults.exit_code, 0) << defaults.err;
  EXPECT_NE(Slurp(dir_ / "defaults" / "summary.json").find("\"particles\": 100,"),
            std::string::npos);
  ExpectRejected("run", 2, "key input.path: no DR file");
  // A command's usage error names that command's help; an unknown command lists them.
  ExpectRejected("run --config " + Path("config.yaml") + " --frobnicate", 2,
                 "(see wheelslam run --help)");
  ExpectRejected("simulate --bogus", 2, "(see wheelslam simulate --help)");
  ExpectRejected("nosuch", 2,
                 "wheelslam: unknown command 'nosuch'; the commands are run, simulate, posegraph");
  // A failed run leaves neither files nor the folders it made for them.
  std::vector<common::DrRow> bad = good_rows_;
  bad[300].time = bad[299].time - 1.0;
  Write("bad.bin", common::EncodeDrBinary(bad));
  const Result failed = RunCli(Run(Path("bad.bin")) + " --output " + Path("new/deep/out"));
  EXPECT_EQ(failed.exit_code, 3) << failed.err;
  EXPECT_FALSE(fs::exists(dir_ / "new")) << "an empty parent folder left behind";
  fs::create_directories(dir_ / "kept");
  EXPECT_EQ(RunCli(Run(Path("bad.bin")) + " --output " + Path("kept/deep/out")).exit_code, 3);
  EXPECT_TRUE(fs::exists(dir_ / "kept"));
  EXPECT_FALSE(fs::exists(dir_ / "kept" / "deep"));
}

TEST_F(CliTest, BadConfigOrUsageIsExitTwoWithKey) {
  const std::string input = " --input " + Path("good.bin");
  Write("unknown.yaml", "frontend:\n  particle: 10\n");
  ExpectRejected("run --config " + Path("unknown.yaml") + input, 2, "unknown key frontend.particle");
  ExpectRejected("run --config " + Path("config.yaml") + input + " --particles -4", 2,
                 "frontend.particles");
  ExpectRejected("run --config " + Path("config.yaml") + input +
                     " --set frontend.loop.correlation_threshold=1.7",
                 2, "frontend.loop.correlation_threshold");
  ExpectRejected("run --config " + Path("config.yaml") + input + " --set frontend.loop.windw=3", 2,
                 "unknown key frontend.loop.windw");
  Write("malformed.yaml", "frontend: [1, 2\n");
  ExpectRejected("run --config " + Path("malformed.yaml") + input, 2, "malformed YAML");
  ExpectRejected("run --config " + Path("nope.yaml") + input, 2, "nope.yaml");
  ExpectRejected("run --config " + Path("config.yaml") + input + " --frobnicate", 2, "frobnicate");
  ExpectRejected("run --config " + Path("config.yaml") + input + " --set frontend.particles=abc", 2,
                 "frontend.particles");
  ExpectRejected("run --config " + Path("config.yaml") + input + " --set input.data_fraction=0", 2,
                 "input.data_fraction");
}

TEST_F(CliTest, EveryShippedConfigLoads) {
  int configs = 0;
  for (const auto& entry : fs::directory_iterator(fs::path(WHEELSLAM_SOURCE_DIR) / "config")) {
    if (entry.path().extension() != ".yaml") continue;
    ++configs;
    // Loaded and validated on the small synthetic file (the input path is overridden).
    const Result r = RunCli("run --quiet --config " + entry.path().string() + " --input " +
                            Path("good.bin") + " --particles 5 --output " + Path("cfg_" + entry.path().stem().string()));
    EXPECT_EQ(r.exit_code, 0) << entry.path() << "\n" << r.err;
  }
  EXPECT_GE(configs, 2);
}

// Dotted leaf keys of a YAML map.
void LeafKeys(const YAML::Node& node, const std::string& prefix, std::set<std::string>* keys) {
  for (const auto& kv : node) {
    const std::string key = prefix + kv.first.as<std::string>();
    if (kv.second.IsMap()) {
      LeafKeys(kv.second, key + ".", keys);
    } else {
      keys->insert(key);
    }
  }
}

// config/default.yaml lists every key `run` reads (the effective config of a run on it holds
// the keys read, defaults included), each with a one-line comment; the optional input.origin
// keys are listed commented out.
TEST_F(CliTest, DefaultConfigListsEveryKeyWithAComment) {
  const fs::path file = fs::path(WHEELSLAM_SOURCE_DIR) / "config" / "default.yaml";
  const Result r = RunCli("run --quiet --config " + file.string() + " --input " + Path("good.bin") +
                          " --particles 5 --output " + Path("default"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> listed, read;
  LeafKeys(YAML::LoadFile(file.string()), "", &listed);
  LeafKeys(YAML::LoadFile((dir_ / "default" / "config_effective.yaml").string()), "", &read);
  EXPECT_EQ(listed, read);
  EXPECT_GE(listed.size(), 45u);  // input 6, frontend 17, backend 22
  std::ifstream in(file);
  std::string line;
  int keys = 0;
  while (std::getline(in, line)) {
    const size_t colon = line.find(':');
    if (line.empty() || line.find_first_not_of(' ') == line.find('#') || colon == std::string::npos) continue;
    const std::string value = line.substr(colon + 1);
    if (value.find_first_not_of(' ') == std::string::npos) continue;  // a section
    ++keys;
    EXPECT_NE(value.find(" # "), std::string::npos) << "no comment: " << line;
  }
  EXPECT_EQ(keys, static_cast<int>(listed.size()));
  // The commented-out origin is a valid section once uncommented.
  std::string text = Slurp(file);
  ASSERT_NE(text.find("\n  # origin:"), std::string::npos);
  text.replace(text.find("\n  # origin:"), 12, "\n  origin:");
  for (const char* key : {"latitude_deg:", "longitude_deg:", "height_m:", "heading_deg:"}) {
    const size_t at = text.find(std::string("  #   ") + key);
    ASSERT_NE(at, std::string::npos) << key;
    text.replace(at, 6, "    ");
  }
  Write("origin.yaml", text);
  const Result o = RunCli("run --quiet --config " + Path("origin.yaml") + " --input " +
                          Path("good.bin") + " --particles 5 --output " + Path("origin"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(fs::exists(dir_ / "origin" / "trajectories.kml"));
}

// The README key tables are the modules' option tables: the block between <!-- keys:M --> and
// <!-- /keys --> of each README is what `wheelslam config keys --module M` prints.
TEST_F(CliTest, ReadmeKeyTablesComeFromTheOptionTables) {
  const std::pair<const char*, const char*> blocks[] = {{"frontend", "README.md"},
                                                        {"backend", "backend/README.md"},
                                                        {"ins", "ins/README.md"},
                                                        {"convert", "ins/README.md"},
                                                        {"simulation", "simulation/README.md"},
                                                        {"imu", "simulation/README.md"}};
  for (const auto& [module, readme] : blocks) {
    const fs::path out = dir_ / (std::string(module) + ".md");
    const int status = std::system(
        (std::string(WHEELSLAM_EXE_PATH) + " config keys --module " + module + " >" + out.string())
            .c_str());
    ASSERT_EQ(status, 0) << module;
    const std::string table = Slurp(out);
    ASSERT_NE(table.find("| key | unit | range | default | meaning |"), std::string::npos);
    const std::string text = Slurp(fs::path(WHEELSLAM_SOURCE_DIR) / readme);
    const std::string open = "<!-- keys:" + std::string(module) + " -->\n";
    const size_t begin = text.find(open);
    ASSERT_NE(begin, std::string::npos) << readme << " has no " << open;
    const size_t end = text.find("<!-- /keys -->", begin);
    ASSERT_NE(end, std::string::npos) << readme;
    EXPECT_EQ(text.substr(begin + open.size(), end - begin - open.size()), table)
        << readme << ": regenerate the block with `wheelslam config keys --module " << module
        << "`";
  }
  EXPECT_EQ(RunCli("config keys --module nothing").exit_code, 2);
}

using wheelslam::testing::ReadCsv;

// The golden check, literally: config/seq1.yaml, one particle, zero motion noise, --trace.
TEST_F(CliTest, Seq1GoldenThroughTheFiles) {
  const fs::path shared = fs::path(WHEELSLAM_SHARED_DATA) / "wheelslam-seq1";
  if (!fs::exists(shared / "wheel-ins_DR.bin")) GTEST_SKIP() << "shared data absent: " << shared;
  const Result r = RunCli("run --quiet --config " + std::string(WHEELSLAM_SOURCE_DIR) +
                          "/config/seq1.yaml --input " + (shared / "wheel-ins_DR.bin").string() +
                          " --particles 1 --set frontend.motion.distance_std_ratio=0"
                          " --set frontend.motion.heading_increment_std_deg=0 --set backend.enabled=false"
                          " --trace --output " + Path("seq1"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ours = ReadCsv((dir_ / "seq1" / "loop_evaluations.csv").string());
  const auto ref = ReadCsv((shared / "reference_events_default.csv").string());
  ASSERT_EQ(ours.size(), 581u);
  ASSERT_EQ(ours.size(), ref.size());
  int accepted = 0;
  for (size_t j = 0; j < ref.size(); ++j) {
    for (int c : {0, 1, 2, 4, 5, 6}) ASSERT_EQ(ours[j][c], ref[j][c]) << "event " << j;
    EXPECT_NEAR(std::stod(ours[j][3]), std::stod(ref[j][3]), 1e-9);
    EXPECT_NEAR(std::stod(ours[j][7]), std::stod(ref[j][7]), 1e-9 * std::stod(ref[j][7]));
    accepted += ours[j][6] == "1";
  }
  EXPECT_EQ(accepted, 239);
  std::ifstream tum(dir_ / "seq1" / "trajectory_filter.tum");
  const auto traj = ReadCsv((shared / "reference_trajectory_default.csv").string());
  std::string line;
  size_t i = 0;
  while (std::getline(tum, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    double t, x, y;
    ss >> t >> x >> y;  // ENU: x = east, y = north
    ASSERT_LT(i, traj.size());
    EXPECT_NEAR(y, std::stod(traj[i][2]), 1e-6) << "row " << i;
    EXPECT_NEAR(x, std::stod(traj[i][3]), 1e-6) << "row " << i;
    ++i;
  }
  EXPECT_EQ(i, traj.size());
}

}  // namespace
}  // namespace wheelslam
