// `wheelslam simulate` as a user runs it: the files, same seed same bytes, and one clear error line
// with exit code 2 and no output left for every kind of bad scenario or option.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "common/sha256.h"

namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class SimulateCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() / ("wheelslam_simulate_test_" + std::to_string(::getpid()) +
                                        "_" + std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `wheelslam simulate ARGS`; returns the exit code, stderr in *err.
  int Run(const std::string& args, std::string* err = nullptr) {
    const fs::path err_file = dir_ / "stderr.txt";
    const std::string cmd = std::string(WHEELSLAM_EXE_PATH) + " simulate " + args + " 2> '" +
                            err_file.string() + "' > /dev/null";
    const int status = std::system(cmd.c_str());
    if (err) *err = Slurp(err_file);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  fs::path dir_;
};

TEST_F(SimulateCliTest, WritesItsFilesSameSeedSameBytes) {
  const fs::path a = dir_ / "a", b = dir_ / "b", c = dir_ / "c";
  ASSERT_EQ(Run("--scenario default --output " + a.string() + " --seed 4"), 0);
  ASSERT_EQ(Run("--scenario default --output " + b.string() + " --seed 4"), 0);
  ASSERT_EQ(Run("--scenario default --output " + c.string() + " --seed 5"), 0);
  for (const char* f : {"dr.bin", "ground_truth.csv", "ground_truth.tum", "ground_truth.json",
                        "scenario_effective.yaml"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_EQ(Slurp(a / f), Slurp(b / f)) << f;
  }
  EXPECT_NE(Slurp(a / "dr.bin"), Slurp(c / "dr.bin"));
  const std::string gt = Slurp(a / "ground_truth.csv");
  EXPECT_EQ(gt.substr(0, gt.find('\n')), "time,north,east,heading,bank,row");
  const size_t rows = std::count(gt.begin(), gt.end(), '\n') - 1;
  EXPECT_EQ(rows * 32, fs::file_size(a / "dr.bin"));
  // ground_truth.json ties the truth to its DR file (evaluate.py compares it with summary.json).
  const std::string provenance = Slurp(a / "ground_truth.json");
  const std::string dr_sha = wheelslam::common::Sha256File((a / "dr.bin").string());
  EXPECT_NE(provenance.find("\"sha256\": \"" + dr_sha + "\""), std::string::npos) << provenance;
  EXPECT_NE(provenance.find("\"rows\": " + std::to_string(rows) + ","), std::string::npos)
      << provenance;
  EXPECT_NE(Slurp(c / "ground_truth.json"), provenance);
  // ground_truth.tum: one pose per truth row, ENU (x = east = the CSV's third column).
  const std::string tum = Slurp(a / "ground_truth.tum");
  EXPECT_EQ(static_cast<size_t>(std::count(tum.begin(), tum.end(), '\n')), rows + 1);
  const std::string second_csv = gt.substr(gt.find('\n', gt.find('\n') + 1) + 1);
  const std::string second_tum = tum.substr(tum.find('\n', tum.find('\n') + 1) + 1);
  std::istringstream csv_fields(second_csv.substr(0, second_csv.find('\n')));
  double t = 0, north = 0, east = 0;
  char comma;
  csv_fields >> t >> comma >> north >> comma >> east;
  std::istringstream tum_fields(second_tum);
  double tt = 0, x = 0, y = 0;
  tum_fields >> tt >> x >> y;
  EXPECT_NEAR(tt, t, 1e-6);
  EXPECT_NEAR(x, east, 1e-6);
  EXPECT_NEAR(y, north, 1e-6);
  EXPECT_GT(std::abs(east - north), 1e-3);
  // Only the five files: no temporary left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(a), fs::directory_iterator()), 5);
  // With an origin: the ground truth on the earth too, the same bytes again, and the origin in
  // the effective scenario (which reproduces it).
  const std::string origin = " --set origin.latitude_deg=48.1 --set origin.longitude_deg=11.6";
  ASSERT_EQ(Run("--scenario default --output " + (dir_ / "g1").string() + " --seed 4" + origin), 0);
  ASSERT_EQ(Run("--scenario " + (dir_ / "g1" / "scenario_effective.yaml").string() + " --output " +
                (dir_ / "g2").string()),
            0);
  for (const char* f : {"ground_truth.kml", "ground_truth.geojson", "dr.bin"}) {
    EXPECT_EQ(Slurp(dir_ / "g1" / f), Slurp(dir_ / "g2" / f)) << f;
  }
  EXPECT_EQ(Slurp(dir_ / "g1" / "dr.bin"), Slurp(a / "dr.bin"));
  EXPECT_NE(Slurp(dir_ / "g1" / "ground_truth.geojson").find("[11.600000000,48.100000000,0.000]"),
            std::string::npos);
  EXPECT_NE(Run("--scenario default --output " + (dir_ / "g3").string() +
                " --set origin.latitude_deg=91 --set origin.longitude_deg=11.6"),
            0);
  EXPECT_FALSE(fs::exists(dir_ / "g3"));
}

TEST_F(SimulateCliTest, HelpListsEveryScenarioAndQuietIsQuiet) {
  const fs::path help_file = dir_ / "help.txt";
  ASSERT_EQ(std::system((std::string(WHEELSLAM_EXE_PATH) + " simulate --help > '" +
                         help_file.string() + "'").c_str()),
            0);
  const std::string help = Slurp(help_file);
  int scenarios = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(WHEELSLAM_SOURCE_DIR) / "config" / "scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NE(help.find(entry.path().stem().string()), std::string::npos)
        << entry.path().stem() << "\n" << help;
    ++scenarios;
  }
  EXPECT_GE(scenarios, 9);
  std::string err;
  ASSERT_EQ(Run("--scenario default --set plan.laps=1 --quiet --output " + (dir_ / "q").string(),
                &err),
            0);
  EXPECT_EQ(err, "");
  ASSERT_EQ(Run("--scenario default --set plan.laps=1 --output " + (dir_ / "l").string(), &err), 0);
  EXPECT_NE(err.find("wheelslam simulate: default"), std::string::npos) << err;
}

TEST_F(SimulateCliTest, EffectiveScenarioIsLoadableAndReproducesTheRun) {
  const fs::path a = dir_ / "a", b = dir_ / "b";
  ASSERT_EQ(Run("--scenario default --output " + a.string() +
                " --seed 3 --set plan.laps=2 --set vehicle.speed_mps=5.5"),
            0);
  ASSERT_EQ(
      Run("--scenario " + (a / "scenario_effective.yaml").string() + " --output " + b.string()), 0);
  EXPECT_EQ(Slurp(a / "dr.bin"), Slurp(b / "dr.bin"));
  EXPECT_EQ(Slurp(a / "ground_truth.csv"), Slurp(b / "ground_truth.csv"));
}

TEST_F(SimulateCliTest, BadScenariosGiveOneLineExitTwoAndNoOutput) {
  const std::string good =
      Slurp(std::string(WHEELSLAM_SOURCE_DIR) + "/config/scenarios/default.yaml");
  struct Case {
    std::string what, args, must_name;
  };
  std::string unknown = good + "vehicle:\n  sped_mps: 3\n";
  unknown = good;
  unknown.replace(unknown.find("vehicle:\n"), 9, "vehicle:\n  sped_mps: 3\n");
  std::string bad_value = good;
  bad_value.replace(bad_value.find("speed_mps: 6.6"), 14, "speed_mps: -6");
  std::string bad_leg = good;
  bad_leg.replace(bad_leg.find("\"avenue reverse\""), 16, "\"avenue backwards\"");
  const std::vector<Case> cases = {
      {"unknown key", "--scenario " + Write("unknown.yaml", unknown), "vehicle.sped_mps"},
      {"malformed YAML", "--scenario " + Write("malformed.yaml", "plan:\n  laps: [3\n"),
       "malformed.yaml"},
      {"bad value", "--scenario " + Write("bad_value.yaml", bad_value), "vehicle.speed_mps"},
      {"bad leg", "--scenario " + Write("bad_leg.yaml", bad_leg), "plan.legs[1]"},
      {"missing file", "--scenario " + (dir_ / "missing.yaml").string(), "missing.yaml"},
      {"unknown name", "--scenario no_such_scenario", "no_such_scenario"},
      {"unknown --set key", "--scenario default --set plan.lapz=3", "plan.lapz"},
      {"bad --set value", "--scenario default --set plan.laps=many", "plan.laps"},
      {"--set without =", "--scenario default --set plan.laps", "plan.laps"},
      {"negative seed", "--scenario default --seed -3", "--seed"},
      {"unknown option", "--scenario default --sede 3", "--sede"},
      {"impossible plan", "--scenario default --set network.roads.avenue.lane_width_m=0.5",
       "vehicle.min_turn_radius_m"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const fs::path out = dir_ / ("out_" + std::to_string(&c - &cases[0]));
    std::string err;
    EXPECT_EQ(Run(c.args + " --output " + out.string(), &err), 2) << err;
    EXPECT_NE(err.find(c.must_name), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(fs::exists(out)) << "output left behind";
  }
}

}  // namespace

namespace {

// The size estimate up front names the key of its largest part (issue 25): the route, the rows of
// a fine row spacing, the samples of --imu; a large drive states it and shows its progress.
TEST_F(SimulateCliTest, TheSizeIsEstimatedUpFrontAndALargeDriveShowsProgress) {
  const std::string out = " --output " + (dir_ / "out").string();
  const auto refused = [&](const std::string& args, const std::string& fragment) {
    const int status = std::system(
        ("WHEELSLAM_MEMORY_LIMIT_MB=100 " + std::string(WHEELSLAM_EXE_PATH) +
         " simulate --scenario robot " + args + out + " 2> '" + (dir_ / "e.txt").string() + "'")
            .c_str());
    const std::string err = Slurp(dir_ / "e.txt");
    EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2) << args << ": " << err;
    EXPECT_NE(err.find(fragment), std::string::npos) << args << ": " << err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << args;
  };
  refused("--set plan.laps=200", "key plan.laps: a route of up to 127 km");
  refused("--set plan.laps=100 --set simulation.row_spacing_m=0.05",
          "key simulation.row_spacing_m: a route of up to 63.5 km (plan.laps x the legs' roads), "
          "1.27e+06 rows needs at least");
  refused("--set plan.laps=20 --imu",
          "key imu.rate_hz: a route of up to 12.7 km (plan.laps x the "
          "legs' roads), 2.54e+04 rows, 1.82e+06 IMU samples needs");
  // A 22 km bound: the estimate and the stages on stderr, then the summary line.
  std::string err;
  ASSERT_EQ(Run("--scenario robot --set plan.laps=35" + out, &err), 0) << err;
  EXPECT_EQ(
      err.rfind("wheelslam simulate: a route of up to 22.23 km (plan.laps x the legs' roads), "
                "4.45e+04 rows, about ",
                0),
      0u)
      << err;
  for (const char* stage : {"road geometry 0%", "terrain 0%", "rows 50%", "rows 100%"}) {
    EXPECT_NE(err.find(std::string("wheelslam simulate: ") + stage), std::string::npos)
        << stage << "\n"
        << err;
  }
  EXPECT_NE(err.find("wheelslam simulate: robot (seed 1)"), std::string::npos) << err;
}

}  // namespace

namespace {

// The lines of a text file.
std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream in(line);
  for (std::string field; std::getline(in, field, ',');) fields.push_back(field);
  return fields;
}

// simulate --drives N (issue 26): N = 1 is a plain run byte for byte; N >= 2 writes one complete
// folder per drive (drive 1 the plain run) and drives.csv, whose start poses are where each
// drive's truth starts; each drive's effective scenario reproduces it.
TEST_F(SimulateCliTest, DrivesWriteOneFolderPerDriveOfOneWorld) {
  const fs::path plain = dir_ / "plain", one = dir_ / "one", three = dir_ / "three";
  ASSERT_EQ(Run("--scenario default --seed 3 --output " + plain.string()), 0);
  ASSERT_EQ(Run("--scenario default --seed 3 --drives 1 --output " + one.string()), 0);
  const std::vector<std::string> files = {"dr.bin", "ground_truth.csv", "ground_truth.tum",
                                          "ground_truth.json", "scenario_effective.yaml"};
  for (const std::string& f : files) EXPECT_EQ(Slurp(one / f), Slurp(plain / f)) << f;
  std::string err;
  ASSERT_EQ(Run("--scenario default --seed 3 --drives 3 --output " + three.string(), &err), 0);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 3) << err;  // a summary line per drive
  for (const std::string& f : files) {
    if (f != "ground_truth.json") EXPECT_EQ(Slurp(three / "drive_1" / f), Slurp(plain / f)) << f;
  }
  const std::vector<std::string> table = Lines(Slurp(three / "drives.csv"));
  ASSERT_EQ(table.size(), 4u);
  EXPECT_EQ(table[0],
            "drive,folder,start_north,start_east,start_heading,rows,length_m,seed,reverse,"
            "start_leg");
  for (int k = 1; k <= 3; ++k) {
    SCOPED_TRACE(k);
    const std::vector<std::string> row = Split(table[k]);
    ASSERT_EQ(row.size(), 10u);
    // default's two legs: drive 2 reversed, drives 2 and 3 start at the second leg.
    EXPECT_EQ(row[8] + "," + row[9], k == 1 ? "0,0" : (k == 2 ? "1,1" : "0,1"));
    EXPECT_EQ(row[0], std::to_string(k));
    EXPECT_EQ(row[1], "drive_" + std::to_string(k));
    const fs::path folder = three / row[1];
    // The truth's first row starts where drives.csv says; its rows are the DR's.
    const std::vector<std::string> truth = Lines(Slurp(folder / "ground_truth.csv"));
    const std::vector<std::string> first = Split(truth.at(1));
    EXPECT_EQ(first[1], row[2]);
    EXPECT_EQ(first[2], row[3]);
    EXPECT_EQ(first[3], row[4]);
    EXPECT_EQ(std::to_string(truth.size() - 1), row[5]);
    EXPECT_EQ(fs::file_size(folder / "dr.bin"), 32 * (truth.size() - 1));
    if (k == 1) EXPECT_EQ(row[2] + "," + row[3], "0.000000,0.000000");
    if (k > 1) EXPECT_GT(std::hypot(std::stod(row[2]), std::stod(row[3])), 300.0);
    // ground_truth.json: its own dr.bin's SHA-256, and the start pose.
    const std::string json = Slurp(folder / "ground_truth.json");
    EXPECT_NE(json.find(wheelslam::common::Sha256File((folder / "dr.bin").string())),
              std::string::npos);
    const nlohmann::json start = nlohmann::json::parse(json).at("start_pose");
    EXPECT_NEAR(start.at("north").get<double>(), std::stod(row[2]), 1e-6);
    EXPECT_NEAR(start.at("east").get<double>(), std::stod(row[3]), 1e-6);
    EXPECT_NEAR(start.at("heading").get<double>(), std::stod(row[4]), 1e-9);
  }
  EXPECT_NE(Slurp(three / "drive_2" / "dr.bin"), Slurp(three / "drive_3" / "dr.bin"));
  // Drive 2's effective scenario reproduces it (its seed, plan, terrain and frame are keys).
  const fs::path again = dir_ / "again";
  ASSERT_EQ(Run("--scenario " + (three / "drive_2" / "scenario_effective.yaml").string() +
                " --output " + again.string()),
            0);
  for (const char* f : {"dr.bin", "ground_truth.csv", "ground_truth.tum"}) {
    EXPECT_EQ(Slurp(again / f), Slurp(three / "drive_2" / f)) << f;
  }
  // The same command again replaces the folder (it is simulate's), with the same bytes.
  const std::string table_before = Slurp(three / "drives.csv");
  ASSERT_EQ(Run("--scenario default --seed 3 --drives 3 --output " + three.string()), 0);
  EXPECT_EQ(Slurp(three / "drives.csv"), table_before);
}

TEST_F(SimulateCliTest, BadDrivesGiveOneLineExitTwoAndNoOutput) {
  for (const std::string& n : {"0", "-1", "two", "65", "2.5"}) {
    SCOPED_TRACE(n);
    const fs::path out = dir_ / ("out_" + n);
    std::string err;
    EXPECT_EQ(Run("--scenario default --drives " + n + " --output " + out.string(), &err), 2);
    EXPECT_NE(err.find("--drives"), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(fs::exists(out));
  }
  // A drive that cannot be driven: named, and nothing written (not even drive 1).
  const fs::path out = dir_ / "bad_plan";
  std::string err;
  EXPECT_EQ(Run("--scenario default --drives 2 --set 'drives.2.legs=[avenue forward from=300]' "
                "--output " + out.string(),
                &err),
            2);
  EXPECT_NE(err.find("drive 2 of 2"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
