// `wheelslam simulate`: a scenario (config/scenarios/NAME.yaml or a file) to a simulated Wheel-INS
// DR file with its ground truth: dr.bin, ground_truth.csv, ground_truth.tum (TUM, ENU),
// ground_truth.json (which DR file the truth belongs to), scenario_effective.yaml.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "apps/build_info.h"
#include "apps/command.h"
#include "common/geo_options.h"
#include "apps/imu_synthesis_options.h"
#include "apps/simulation_options.h"
#include "common/config.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/memory.h"
#include "common/output_set.h"
#include "common/sha256.h"
#include "common/trajectory_io.h"
#include "simulation/drives.h"
#include "simulation/imu_synthesis.h"
#include "simulation/scenario_paths.h"
#include "simulation/simulator.h"

namespace wheelslam::apps {
namespace {

struct SimulateArgs {
  std::string scenario;
  std::string output;
  int seed = -1;
  std::vector<std::string> overrides;
  bool imu = false;
  bool quiet = false;
  int drives = 1;  ///< --drives N: drives of one world (simulation/drives.h)
};

std::string ImuTruthCsv(const simulation::ImuSynthesisResult& imu) {
  std::string out = "time,north,east,heading,bank,distance,speed\n";
  out.reserve(out.size() + imu.truth.size() * 80);
  for (const simulation::ImuTruth& t : imu.truth) {
    out += common::Format("%.6f,%.6f,%.6f,%.9f,%.9f,%.6f,%.6f\n", t.time, t.north, t.east,
                          t.heading, t.bank, t.distance, t.speed);
  }
  return out;
}

std::string GroundTruthCsv(const simulation::SimulationResult& result) {
  std::string out = "time,north,east,heading,bank,row\n";
  out.reserve(out.size() + result.truth.size() * 64);
  for (size_t i = 0; i < result.truth.size(); ++i) {
    const simulation::TruthRow& t = result.truth[i];
    out += common::Format("%.6f,%.6f,%.6f,%.9f,%.9f,%zu\n", t.time, t.north, t.east, t.heading,
                          t.bank, i);
  }
  return out;
}

common::Trajectory TruthTrajectory(const simulation::SimulationResult& result) {
  common::Trajectory t;
  t.times.reserve(result.truth.size());
  t.poses.reserve(result.truth.size());
  for (const simulation::TruthRow& r : result.truth) {
    t.times.push_back(r.time);
    t.poses.push_back({r.north, r.east, r.heading});
  }
  return t;
}

// ground_truth.json: the provenance of the ground truth, so that evaluation can tell a run of
// this simulation's dr.bin (or imu.bin, through `wheelslam ins`) from one of another: the
// data files' SHA-256 (as summary.json's provenance.input_sha256 of a run records its input),
// the DR rows and time span, the scenario and seed.
std::string GroundTruthProvenance(const simulation::Scenario& scenario,
                                  const simulation::SimulationResult& result,
                                  const std::string& dr_bytes, const std::string* imu_bytes,
                                  bool start_pose) {
  nlohmann::json j;
  j["ground_truth"] = {"ground_truth.csv", "ground_truth.tum"};
  j["scenario"] = scenario.name;
  j["seed"] = scenario.seed;
  j["dr"] = {{"file", "dr.bin"},
             {"sha256", common::Sha256Hex(dr_bytes)},
             {"rows", result.dr.size()},
             {"time_first_s", result.dr.empty() ? 0.0 : result.dr.front().time},
             {"time_last_s", result.dr.empty() ? 0.0 : result.dr.back().time}};
  if (imu_bytes != nullptr) {
    j["imu"] = {{"file", "imu.bin"}, {"sha256", common::Sha256Hex(*imu_bytes)}};
  }
  if (start_pose) {  // a drive of a multi-drive world: where it starts in drive 1's frame
    const simulation::TruthRow& t = result.truth.front();
    j["start_pose"] = {{"north", t.north}, {"east", t.east}, {"heading", t.heading}};
  }
  j["version"] = Version();
  return j.dump(2) + "\n";
}

// An upper bound of the route's length before it is built: each leg drives at most its road
// (twice round a closed one, where a leg may wrap) plus a connector, every lap.
double RouteLengthBound(const simulation::Scenario& sc) {
  double total = 0.0;
  for (const simulation::LegOptions& leg : sc.plan.legs) {
    for (const simulation::RoadOptions& road : sc.roads) {
      if (road.name != leg.road) continue;
      double length = 0.0;
      for (size_t i = 1; i < road.points.size(); ++i) length += (road.points[i] - road.points[i - 1]).norm();
      if (road.closed && road.points.size() > 1) {
        length += (road.points.front() - road.points.back()).norm();
        length *= 2.0;
      }
      total += length + sc.plan.max_connector_m;
    }
  }
  return total * sc.plan.laps;
}

// The memory the drive needs, estimated before any work, and the key that sets its largest part:
// the route (2.1-2.3 KB per metre driven measured, a 100 km road and the robot at 40 laps; 1 KB per
// metre of the bound is a lower estimate), its DR rows (180 bytes each measured at 0.05 m rows:
// the rows, the truth, the files) and, with --imu, the samples (114 bytes each measured: the
// samples, their truth, imu.bin) over the route at cruise speed.
struct SizeEstimate {
  double bound_m = 0.0;
  double rows = 0.0;
  double samples = 0.0;
  double bytes = 0.0;
  std::string key;
};

SizeEstimate EstimateSize(const simulation::Scenario& sc,
                          const simulation::ImuSynthesisOptions& imu, bool with_imu) {
  SizeEstimate e;
  e.bound_m = RouteLengthBound(sc);
  e.rows = e.bound_m / sc.row_spacing_m + 1.0;
  if (with_imu) {
    e.samples = imu.rate_hz * (e.bound_m / sc.vehicle.speed_mps + imu.static_start_s +
                               imu.static_end_s);
  }
  const double route = 1024.0 * e.bound_m, rows = 160.0 * e.rows, samples = 112.0 * e.samples;
  e.bytes = route + rows + samples;
  e.key = samples > std::max(route, rows) ? "imu.rate_hz"
          : rows > route                  ? "simulation.row_spacing_m"
                                          : "plan.laps";
  return e;
}

std::string Describe(const SizeEstimate& e) {
  std::string text = common::Format(
      "a route of up to %.4g km (plan.laps x the legs' roads), %.3g rows", e.bound_m / 1000.0,
      e.rows);
  if (e.samples > 0.0) text += common::Format(", %.3g IMU samples", e.samples);
  return text;
}

// Progress on stderr for a drive that takes a while: up front for a large one (a route bound over
// 20 km or 256 MiB), else from its first second on: the size estimate, then each stage as it
// starts and the rows made (a rewritten line on a terminal, every 10 % otherwise).
class SimulateProgress {
 public:
  explicit SimulateProgress(const SizeEstimate& size)
      : size_(size),
        start_(Clock::now()),
        tty_(isatty(2) != 0),
        large_(size.bound_m > 2e4 || size.bytes > 256.0 * 1024 * 1024) {}
  void Update(const char* stage, double fraction) {
    const double seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    if (!large_ && seconds < 1.0) return;
    if (!announced_) {
      std::fprintf(stderr, "wheelslam simulate: %s, about %s of memory\n", Describe(size_).c_str(),
                   common::FormatBytes(size_.bytes).c_str());
      announced_ = true;
    }
    const int percent = static_cast<int>(100.0 * fraction);
    const bool new_stage = stage != stage_;
    if (tty_) {
      if (!new_stage && percent == percent_) return;
      std::fprintf(stderr, "\rwheelslam simulate: %s %3d%% (%.0f s)%s", stage, percent, seconds,
                   std::string(stage) == "done" ? "\n" : "");
    } else if (new_stage || percent >= next_percent_) {
      std::fprintf(stderr, "wheelslam simulate: %s %d%% (%.0f s)\n", stage, percent, seconds);
      next_percent_ = percent / 10 * 10 + 10;
    }
    if (new_stage && !tty_) next_percent_ = percent / 10 * 10 + 10;
    stage_ = stage;
    percent_ = percent;
  }
  /// Ends a terminal's rewritten line.
  void Done() {
    if (announced_ && tty_) Update("done", 1.0);
  }

 private:
  using Clock = std::chrono::steady_clock;
  SizeEstimate size_;
  Clock::time_point start_;
  bool tty_;
  bool large_;
  bool announced_ = false;
  const char* stage_ = "";
  int percent_ = -1;
  int next_percent_ = 10;
};

// The scenario as the command reads it: the file, --set, --seed, then `drive_keys` (a drive's
// own seed, terrain, plan and frame in a multi-drive world), every key checked.
struct LoadedScenario {
  std::string path;
  common::Config config;
  simulation::Scenario scenario;
  simulation::ImuSynthesisOptions imu;
};

LoadedScenario LoadScenario(const SimulateArgs& args, const std::vector<std::string>& drive_keys) {
  const std::string path =
      simulation::ResolveScenario(args.scenario, simulation::CurrentExecutablePath());
  LoadedScenario s{path, common::Config::FromFile(path), {}, {}};
  for (const std::string& assignment : args.overrides) s.config.Override(assignment);
  if (args.seed >= 0) s.config.Override("simulation.seed=" + std::to_string(args.seed));
  for (const std::string& assignment : drive_keys) s.config.Override(assignment);
  s.scenario = ReadScenario(&s.config, std::filesystem::path(path).stem().string());
  s.imu = ReadImuSynthesisOptions(&s.config);
  s.config.CheckAllKeysUsed();
  return s;
}

// Drive k's keys (simulation/drives.h) as --set assignments, so that its scenario_effective.yaml
// holds them and reproduces the drive.
std::vector<std::string> DriveKeys(const simulation::Scenario& drive) {
  YAML::Emitter legs;
  legs << YAML::Flow << YAML::BeginSeq;
  for (const simulation::LegOptions& leg : drive.plan.legs) {
    legs << YAML::DoubleQuoted << simulation::LegPhrase(leg);
  }
  legs << YAML::EndSeq;
  return {"simulation.seed=" + std::to_string(drive.seed),
          "terrain.seed=" + std::to_string(drive.terrain.seed),
          "plan.laps=" + std::to_string(drive.plan.laps), "plan.legs=" + std::string(legs.c_str()),
          common::Format("simulation.frame_origin_m=[%.17g, %.17g]", drive.frame_origin->x(),
                         drive.frame_origin->y())};
}

// One drive: its size checked before any work, the simulation (with --imu the raw IMU data too)
// and its files into `output` under `folder` ("" or "drive_K/"); `drive` names it in errors.
simulation::SimulationResult SimulateDrive(const LoadedScenario& s, const SimulateArgs& args,
                                           const std::string& drive, common::OutputSet* output,
                                           const std::string& folder, bool start_pose) {
  const simulation::Scenario& scenario = s.scenario;
  // Size before any work. The route's 5 cm steps and rows are counted in int: at most 5e7 m.
  const SizeEstimate size = EstimateSize(scenario, s.imu, args.imu);
  if (!(size.bound_m <= 5e7)) {
    throw common::ConfigError(
        s.path + ": " + drive + "key plan.laps: the route may be up to " +
        common::Format("%.4g", size.bound_m / 1000.0) +
        " km long (plan.laps x the legs' roads), more than the 50000 km the simulator counts");
  }
  common::CheckMemory(size.bytes, s.path + ": " + drive + "key " + size.key, Describe(size));
  // The folder is replaced as a whole at the end, or nothing changes: checked before any work.
  std::optional<common::OutputSet> own;
  if (output == nullptr) output = &own.emplace(args.output, "simulate");
  SimulateProgress progress(size);
  simulation::SimulationResult result;
  try {
    result = simulation::Simulate(
        scenario, [&progress](const char* stage, double f) { progress.Update(stage, f); });
  } catch (const common::ConfigError& e) {
    throw common::ConfigError(s.path + ": " + drive + e.what());
  }
  std::string imu_bytes;
  if (args.imu) {
    // Raw wheel-IMU data of the same drive (--imu): imu.bin, its truth, and the ins config.
    progress.Update("IMU synthesis", 0.0);
    const simulation::ImuSynthesisResult imu = simulation::SynthesizeImu(scenario, s.imu);
    imu_bytes = common::EncodeImuBinary(imu.samples);
    output->Write(folder + "imu.bin", imu_bytes);
    output->Write(folder + "imu_truth.csv", ImuTruthCsv(imu));
    output->Write(folder + "ins.yaml",
                  InsConfigForSimulation(scenario, s.imu, result.truth.front().heading));
  }
  const std::string dr_bytes = common::EncodeDrBinary(result.dr);
  output->Write(folder + "dr.bin", dr_bytes);
  output->Write(folder + "ground_truth.csv", GroundTruthCsv(result));
  output->Write(folder + "ground_truth.json",
                GroundTruthProvenance(scenario, result, dr_bytes, args.imu ? &imu_bytes : nullptr,
                                      start_pose));
  const common::Trajectory truth = TruthTrajectory(result);
  {
    std::ostringstream tum;  // the same poses in the TUM/ENU convention of the run's files
    common::WriteTum(tum, truth);
    output->Write(folder + "ground_truth.tum", tum.str());
  }
  if (scenario.origin) {  // the ground truth on the earth: ground_truth.kml, ground_truth.geojson
    common::WriteGeoFiles(output, folder + "ground_truth",
                          "wheelslam simulate: " + scenario.name + " ground truth",
                          *scenario.origin, {{"ground truth", &truth, common::TrackColor("truth")}},
                          {});
  }
  output->Write(
      folder + "scenario_effective.yaml",
      "# wheelslam simulate: the scenario after defaults, --set and --seed; loadable with\n"
      "# --scenario FILE to reproduce the same files.\n" +
          s.config.EffectiveYaml());
  if (own) own->Commit();
  progress.Done();
  return result;
}

// The summary line of a drive.
std::string Summary(const simulation::Scenario& scenario, const simulation::SimulationResult& result,
                    const std::string& drive, const std::string& output) {
  return common::Format(
      "wheelslam simulate: %s%s (seed %llu): %.2f km, %d lap%s of %.0f m, %zu rows, %.0f s "
      "(mean %.2f m/s), %d stop%s, %d lane change%s, distance scale error %+.3f %% -> %s\n",
      scenario.name.c_str(), drive.c_str(), static_cast<unsigned long long>(scenario.seed),
      result.true_length_m / 1000.0, result.laps, result.laps == 1 ? "" : "s", result.lap_length_m,
      result.dr.size(), result.duration_s, result.true_length_m / result.duration_s, result.stops,
      result.stops == 1 ? "" : "s", result.lane_changes, result.lane_changes == 1 ? "" : "s",
      100.0 * result.distance_scale_error, output.c_str());
}

// simulate --drives N (N >= 2): one world, N drives into DIR/drive_1 .. DIR/drive_N (drive 1 is
// the plain simulation), their start poses in drive 1's frame in DIR/drives.csv.
int RunDrives(const SimulateArgs& args) {
  const LoadedScenario first = LoadScenario(args, {});
  common::OutputSet output(args.output, "simulate");
  std::string table =
      "drive,folder,start_north,start_east,start_heading,rows,length_m,seed,reverse,start_leg\n";
  Eigen::Vector2d drive1_start = Eigen::Vector2d::Zero();
  std::string summaries;  // on stderr once every drive is written
  for (int k = 1; k <= args.drives; ++k) {
    const std::string folder = "drive_" + std::to_string(k);
    const std::string drive = "drive " + std::to_string(k) + " of " + std::to_string(args.drives);
    simulation::DrivePlan plan;
    const simulation::Scenario scenario =
        simulation::DriveScenario(first.scenario, k, args.drives, drive1_start, &plan);
    std::optional<LoadedScenario> own;  // drive 1 is the scenario as loaded
    const LoadedScenario& s = k == 1 ? first : own.emplace(LoadScenario(args, DriveKeys(scenario)));
    const simulation::SimulationResult result =
        SimulateDrive(s, args, drive + ": ", &output, folder + "/", true);
    if (k == 1) drive1_start = result.start_position;
    const simulation::TruthRow& start = result.truth.front();
    table += common::Format("%d,%s,%.6f,%.6f,%.9f,%zu,%.3f,%llu,%d,%d\n", k, folder.c_str(),
                            start.north, start.east, start.heading, result.dr.size(),
                            result.true_length_m, static_cast<unsigned long long>(s.scenario.seed),
                            plan.reverse ? 1 : 0, plan.start_leg);
    const char* how = plan.reverse_dropped ? " (forward: its reversed lap does not drive)"
                      : plan.reverse       ? " (reversed)"
                                           : "";
    summaries += Summary(s.scenario, result, " " + drive + how, args.output + "/" + folder);
  }
  output.Write("drives.csv", table);
  output.Commit();
  if (!args.quiet) std::cerr << summaries;
  return 0;
}

int RunSimulate(const SimulateArgs& args) {
  if (args.drives > 1) return RunDrives(args);
  const LoadedScenario s = LoadScenario(args, {});
  const simulation::SimulationResult result = SimulateDrive(s, args, "", nullptr, "", false);
  if (!args.quiet) std::cerr << Summary(s.scenario, result, "", args.output);
  return 0;
}

const CommandRegistrar kSimulate({
    "simulate",
    "Simulate a Wheel-INS run on a scenario: writes dr.bin, ground_truth.csv, ground_truth.tum "
    "and scenario_effective.yaml",
    [](CLI::App* sub) -> std::function<int()> {
      auto args = std::make_shared<SimulateArgs>();
      std::string names;  // the scenarios shipped beside the program, all of them
      for (const std::string& name :
           simulation::ListScenarios(simulation::CurrentExecutablePath())) {
        names += (names.empty() ? "" : ", ") + name;
      }
      sub->add_option("--scenario", args->scenario,
                      "scenario NAME (config/scenarios/NAME.yaml: " +
                          (names.empty() ? std::string("none found") : names) +
                          ") or a scenario FILE")
          ->required();
      sub->add_option("--output", args->output, "output folder (created if needed)")->required();
      sub->add_option("--seed", args->seed,
                      "simulation seed (simulation.seed), independent of the "
                      "filter's seed")
          ->check(CLI::Range(0, INT_MAX));
      sub->add_flag("--imu", args->imu,
                    "also write the raw wheel-IMU data of the drive: imu.bin (Wheel-INS binary), "
                    "imu_truth.csv and ins.yaml (the config for `wheelslam ins`)");
      sub->add_option("--set", args->overrides,
                      "override a scenario key by its dotted path, e.g. --set plan.laps=3 "
                      "(repeatable; applied in order)")
          ->type_name("KEY=VALUE");
      sub->add_option("--drives", args->drives,
                      "drives of one world (roads, terrain): N >= 2 writes OUTPUT/drive_1 .. "
                      "drive_N and OUTPUT/drives.csv; each drive its own seed, start and plan")
          ->check(CLI::Range(1, simulation::kMaxDrives));
      sub->add_flag("--quiet", args->quiet, "no summary line on stderr");
      return [args] { return RunSimulate(*args); };
    },
    20,
});

}  // namespace
}  // namespace wheelslam::apps
