#include "apps/simulation_options.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "common/error.h"
#include "common/geo_options.h"
#include "common/option_table.h"
#include "simulation/kml_route.h"

namespace wheelslam::apps {
namespace {

using simulation::LegOptions;
using simulation::RoadOptions;
using simulation::Scenario;

// A finite number in a YAML scalar.
bool ReadNumber(const YAML::Node& node, double* value) {
  if (!node.IsScalar()) return false;
  try {
    size_t used = 0;
    const std::string text = node.Scalar();
    *value = std::stod(text, &used);
    return used == text.size() && std::isfinite(*value);
  } catch (const std::exception&) {
    return false;
  }
}

// points: [[north, east], ...] or [[north, east, corner radius], ...] (a radius per vertex).
std::vector<Eigen::Vector2d> ReadPoints(common::Config* config, const std::string& key,
                                        std::vector<double>* radii) {
  std::vector<Eigen::Vector2d> points;
  const std::optional<YAML::Node> list = config->GetList(key);
  if (!list) config->Fail(key, "missing: a road needs points: [[north, east], ...] in metres");
  bool any_radius = false;
  for (size_t i = 0; i < list->size(); ++i) {
    const YAML::Node item = (*list)[i];
    bool ok = item.IsSequence() && (item.size() == 2 || item.size() == 3);
    double v[3] = {0.0, 0.0, std::numeric_limits<double>::quiet_NaN()};
    for (size_t c = 0; ok && c < item.size(); ++c) ok = ReadNumber(item[c], &v[c]);
    if (!ok) {
      config->Fail(key, "point " + std::to_string(i) +
                            ": expected [north, east] or [north, east, corner radius] in metres");
    }
    points.emplace_back(v[0], v[1]);
    radii->push_back(v[2]);
    any_radius = any_radius || !std::isnan(v[2]);
  }
  if (!any_radius) radii->clear();
  return points;
}

// "ROAD [forward|reverse] [lane=N] [from=M] [to=M] [speed=V]".
LegOptions ParseLeg(const common::Config& config, const std::string& key, const std::string& text) {
  LegOptions leg;
  leg.text = text;
  std::istringstream in(text);
  std::string token;
  auto number = [&](const std::string& name, const std::string& value) {
    try {
      size_t used = 0;
      const double v = std::stod(value, &used);
      if (used == value.size() && std::isfinite(v)) return v;
    } catch (const std::exception&) {
    }
    config.Fail(key, "'" + text + "': " + name + "=" + value + " is not a number");
  };
  if (!(in >> leg.road))
    config.Fail(
        key, "empty leg, expected \"ROAD [forward|reverse] [lane=N] [from=M] [to=M] [speed=V]\"");
  while (in >> token) {
    const auto eq = token.find('=');
    const std::string name = token.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : token.substr(eq + 1);
    if (token == "forward") {
      leg.reverse = false;
    } else if (token == "reverse") {
      leg.reverse = true;
    } else if (name == "lane" && eq != std::string::npos) {
      const double v = number(name, value);
      if (v != std::floor(v) || v < 0 || v > 64)
        config.Fail(key, "'" + text + "': lane=" + value + " is not a lane index 0, 1, ...");
      leg.lane = static_cast<int>(v);
    } else if (name == "from" && eq != std::string::npos) {
      leg.from_m = number(name, value);
    } else if (name == "to" && eq != std::string::npos) {
      leg.to_m = number(name, value);
    } else if (name == "speed" && eq != std::string::npos) {
      leg.speed_mps = number(name, value);
    } else {
      config.Fail(key, "'" + text + "': unknown word '" + token +
                           "', expected forward, reverse, lane=N, from=M, to=M or speed=V");
    }
  }
  return leg;
}

RoadOptions ReadRoad(common::Config* c, const std::string& name) {
  RoadOptions road;
  road.name = name;
  const std::string p = "network.roads." + name + ".";
  const std::string d = "network.road_defaults.";
  if (c->Has(p + "kml")) {
    // Real geometry: a KML route read in place (e.g. ../shared/data/routes/), thinned to
    // kml_spacing_m; the path is relative to the scenario file.
    if (c->Has(p + "points")) c->Fail(p + "points", "give either points or kml, not both");
    const std::string kml = c->GetPath(p + "kml", "");
    const double spacing = c->GetDouble(p + "kml_spacing_m", 2.0);
    if (!(spacing >= 1.0 && spacing <= 100.0)) {
      c->Fail(p + "kml_spacing_m", "got " + std::to_string(spacing) + ", expected [1, 100] m");
    }
    try {
      road.points = simulation::KmlPolyline(kml, spacing);
    } catch (const common::ConfigError& error) {
      c->Fail(p + "kml", error.what());
    }
  } else {
    road.points = ReadPoints(c, p + "points", &road.point_radii);
  }
  // Each key: the road's own value, else network.road_defaults, else the built-in default.
  auto real = [&](const std::string& key, double fallback) {
    return c->GetDouble(p + key, c->Has(d + key) ? c->GetDouble(d + key, fallback) : fallback);
  };
  auto integer = [&](const std::string& key, int fallback) {
    return c->GetInt(p + key, c->Has(d + key) ? c->GetInt(d + key, fallback) : fallback);
  };
  auto boolean = [&](const std::string& key, bool fallback) {
    return c->GetBool(p + key, c->Has(d + key) ? c->GetBool(d + key, fallback) : fallback);
  };
  road.closed = boolean("closed", road.closed);
  road.corner_radius_m = real("corner_radius_m", road.corner_radius_m);
  road.lanes = integer("lanes", road.lanes);
  road.lane_width_m = real("lane_width_m", road.lane_width_m);
  road.one_way = boolean("one_way", road.one_way);
  road.crown_offset_m = real("crown_offset_m", road.crown_offset_m);
  road.crown_roll_deg = real("crown_roll_deg", road.crown_roll_deg);
  road.crown_width_m = real("crown_width_m", road.crown_width_m);
  return road;
}

// "key K: got V, expected [lo, hi]".
std::string ScenarioRangeMessage(const std::string& key, double value, const common::Range& range) {
  return "key " + key + ": got " + common::Text10(value) + ", expected " +
         range.Interval(common::Text10);
}

void ReadRoads(common::Config& c, Scenario& s) {
  if (c.Has("network.roads") && c.SectionKeys("network.roads").empty()) {
    c.Fail("network.roads", "expected a section of named roads, e.g. roads: {main: {points: ...}}");
  }
  for (const std::string& name : c.SectionKeys("network.roads"))
    s.roads.push_back(ReadRoad(&c, name));
  // network.road_defaults keys are read by ReadRoad where present; a misspelt one is never read
  // and so is reported by CheckAllKeysUsed().
}

// The legs of a lap at `key` (plan.legs, drives.K.legs): a list of leg phrases.
std::vector<LegOptions> ReadLegList(common::Config& c, const std::string& key) {
  std::vector<LegOptions> out;
  if (const std::optional<YAML::Node> legs = c.GetList(key)) {
    for (size_t i = 0; i < legs->size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      if (!(*legs)[i].IsScalar()) c.Fail(item, "expected a string \"ROAD [forward|reverse] ...\"");
      out.push_back(ParseLeg(c, item, (*legs)[i].Scalar()));
    }
  }
  return out;
}

void ReadLegs(common::Config& c, Scenario& s) { s.plan.legs = ReadLegList(c, "plan.legs"); }

// simulation.frame_origin_m: [north, east] of the network frame.
void ReadFrameOrigin(common::Config& c, Scenario& s) {
  const std::string key = "simulation.frame_origin_m";
  const std::optional<YAML::Node> list = c.GetList(key);
  if (!list) return;
  double v[2] = {0.0, 0.0};
  bool ok = list->size() == 2;
  for (size_t i = 0; ok && i < 2; ++i) ok = ReadNumber((*list)[i], &v[i]);
  if (!ok) c.Fail(key, "expected [north, east] in metres of the network frame");
  s.frame_origin = Eigen::Vector2d(v[0], v[1]);
}

constexpr const char* kTerrainSeedNote = "0 = from the simulation seed";

// terrain.seed: any 64-bit value (not only an int as other seeds), so that the drives of a
// multi-drive world can pin the seed drive 1 derived from its simulation seed.
void ReadTerrainSeed(common::Config& c, Scenario& s) {
  const std::string key = "terrain.seed";
  if (const std::optional<std::string> text = c.GetScalar(key)) {
    bool ok = !text->empty() && text->find_first_not_of("0123456789") == std::string::npos;
    try {
      if (ok) s.terrain.seed = std::stoull(*text);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) c.Fail(key, "got " + *text + ", expected >= 0 (" + kTerrainSeedNote + ")");
  }
  c.RecordEffective(key, YAML::Node(s.terrain.seed));
}

// The drives' own plans: drives.K.{legs, laps, reverse, start_leg} for drive numbers K.
void ReadDrives(common::Config& c, Scenario& s) {
  if (c.Has("drives") && c.SectionKeys("drives").empty()) {
    c.Fail("drives", "expected a section of drive numbers, e.g. drives: {2: {reverse: true}}");
  }
  for (const std::string& name : c.SectionKeys("drives")) {
    const std::string p = "drives." + name;
    simulation::DrivePlanOptions d;
    size_t used = 0;
    try {
      d.drive = std::stoi(name, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != name.size()) {
      c.Fail(p, "expected a drive number 2.." + std::to_string(simulation::kMaxDrives));
    }
    d.legs = ReadLegList(c, p + ".legs");
    if (d.legs.empty() && c.Has(p + ".legs")) c.Fail(p + ".legs", "empty, expected at least one leg");
    if (c.Has(p + ".laps")) d.laps = c.GetInt(p + ".laps", 1);
    if (c.Has(p + ".reverse")) d.reverse = c.GetBool(p + ".reverse", false);
    if (c.Has(p + ".start_leg")) d.start_leg = c.GetInt(p + ".start_leg", 0);
    s.drives.push_back(std::move(d));
  }
}

using common::Plain;
using common::Range;

#define MEMBER(m) WHEELSLAM_MEMBER(Scenario, m)

// The scenario, its roads and its plan.
void AddScenarioRows(common::OptionTable<Scenario>& t) {
  t.Custom(
      "simulation.name",
      [](common::Config& c, Scenario& s) { s.name = c.GetString("simulation.name", s.name); },
      "file stem", "", "", "name in the summary");
  t.Text("simulation.description", MEMBER(description), "free text");
  t.Integer<uint64_t>("simulation.seed", MEMBER(seed), Range(">= 0"),
                      "simulation seed (`--seed`; independent of the filter's)");
  t.Real("simulation.start_time_s", MEMBER(start_time_s), Plain("s"), Range("[-1e12, 1e12]"),
         "time of row 0");
  t.Real("simulation.row_spacing_m", MEMBER(row_spacing_m), Plain("m"), Range("[0.05, 5]"),
         "measured distance between DR rows (`wheelslam run` takes 0.5 m rows only, or resamples "
         "with `input.spacing: resample`)");
  t.Section("simulation.frame_origin_m", ReadFrameOrigin, "m",
            "`[north, east]` of the network frame the ground truth is measured from (absent: the "
            "start point); `simulate --drives` sets it for drives 2.. (drive 1's start)");
  t.Custom("network.roads", ReadRoads, "required", "", "named sections",
           "the roads: `network.roads.NAME.KEY`, below; `network.road_defaults.KEY` sets a road "
           "key for all roads");
  t.Integer("plan.laps", MEMBER(plan.laps), Range("[1, 1000]"), "laps");
  t.Custom("plan.legs", ReadLegs, "required", "", "list",
           "`\"ROAD [forward|reverse] [lane=N] [from=M] [to=M] [speed=V]\"`; default lane: the "
           "rightmost legal for the direction; stations along the road's reference direction");
  t.Real("plan.junction_radius_m", MEMBER(plan.junction_radius_m), Plain("m"), Range("(0, 1000]"),
         "turn radius at junctions");
  t.Real("plan.max_connector_m", MEMBER(plan.max_connector_m), Plain("m"), Range("(0, 10000]"),
         "largest gap a connector bridges");
  t.Real("plan.lane_offset_std_m", MEMBER(plan.lane_offset_std_m), Plain("m"), Range("[0, 10]"),
         "offset in the lane, drawn per leg driven");
  t.Real("plan.lane_wander_std_m", MEMBER(plan.lane_wander_std_m), Plain("m"), Range("[0, 10]"),
         "slow wander in the lane");
  t.Real("plan.lane_wander_correlation_m", MEMBER(plan.lane_wander_correlation_m), Plain("m"),
         Range("(0, 1e6]"), "its correlation length (Gaussian)");
  t.Real("plan.lane_change_length_m", MEMBER(plan.lane_change_length_m), Plain("m"),
         Range("(0, 1000]"), "length of a lane change / offset blend");
  t.Real("plan.lane_changes_per_km", MEMBER(plan.lane_changes_per_km), Plain("1/km"),
         Range("[0, 100]"), "random lane changes");
  t.Real("plan.lap_offset_m", MEMBER(plan.lap_offset_m), Plain("m"), Range("[0, 10]"),
         "lateral offset between laps: each lap on its own line, uniform in +-lap_offset_m / 2 "
         "(0: none)");
}

// The vehicle.
void AddVehicleRows(common::OptionTable<Scenario>& t) {
  t.Real("vehicle.speed_mps", MEMBER(vehicle.speed_mps), Plain("m/s"), Range("(0, 50]"),
         "cruise speed");
  t.Real("vehicle.speed_variation", MEMBER(vehicle.speed_variation), common::kAsTyped,
         Range("[0, 0.5)"), "relative std of the cruise speed");
  t.Real("vehicle.speed_variation_correlation_m", MEMBER(vehicle.speed_variation_correlation_m),
         Plain("m"), Range("(0, 1e6]"), "its correlation length");
  t.Real("vehicle.max_lateral_accel_mps2", MEMBER(vehicle.max_lateral_accel_mps2), Plain("m/s^2"),
         Range("(0, 20]"), "curvature limit");
  t.Real("vehicle.max_accel_mps2", MEMBER(vehicle.max_accel_mps2), Plain("m/s^2"), Range("(0, 20]"),
         "largest acceleration");
  t.Real("vehicle.max_decel_mps2", MEMBER(vehicle.max_decel_mps2), Plain("m/s^2"), Range("(0, 20]"),
         "largest deceleration");
  t.Real("vehicle.min_turn_radius_m", MEMBER(vehicle.min_turn_radius_m), Plain("m"),
         Range("(0, 1000]"), "tighter connectors are plan errors");
  t.Real("vehicle.wheel_radius_m", MEMBER(vehicle.wheel_radius_m), Plain("m"), Range("(0, 2]"),
         "sets the jitter period");
  t.Real("vehicle.stops_per_km", MEMBER(vehicle.stops_per_km), Plain("1/km"), Range("[0, 100]"),
         "occasional stops");
  t.Real("vehicle.stop_min_s", MEMBER(vehicle.stop_min_s), Plain("s"), Range("[0, 3600]"),
         "stop duration, uniform from ...");
  t.Real("vehicle.stop_max_s", MEMBER(vehicle.stop_max_s), Plain("s"),
         Range::CheckedByHand("[stop_min_s, 3600]"), "... to");
}

// The terrain.
void AddTerrainRows(common::OptionTable<Scenario>& t) {
  t.Custom("terrain.seed", ReadTerrainSeed, "0", "", Range(">= 0", kTerrainSeedNote).Described(),
           "seed of the terrain");
  t.Real("terrain.crossfall_std_deg", MEMBER(terrain.crossfall_std_deg), Plain("deg"),
         Range("[0, 20]"), "cross-fall variation along each road (shared by both directions)");
  t.Real("terrain.crossfall_correlation_m", MEMBER(terrain.crossfall_correlation_m), Plain("m"),
         Range("(0, 1e6]"), "its exponential correlation length");
  t.Real("terrain.lane_std_deg", MEMBER(terrain.lane_std_deg), Plain("deg"), Range("[0, 20]"),
         "lane irregularities (flip with direction)");
  t.Real("terrain.lane_correlation_m", MEMBER(terrain.lane_correlation_m), Plain("m"),
         Range("(0, 1e6]"), "their correlation length");
  t.Real("terrain.bank_std_deg", MEMBER(terrain.bank_std_deg), Plain("deg"), Range("[0, 20]"),
         "world field");
  t.Real("terrain.bank_correlation_m", MEMBER(terrain.bank_correlation_m), Plain("m"),
         Range("(0, 1e6]"), "its correlation length");
  t.Integer("terrain.modes", MEMBER(terrain.modes), Range("[16, 4096]"),
            "random Fourier modes per world-field component");
  t.Real("terrain.superelevation_deg", MEMBER(terrain.superelevation_deg), Plain("deg"),
         Range("[0, 10]"), "bank towards the inside of a bend of ...");
  t.Real("terrain.superelevation_radius_m", MEMBER(terrain.superelevation_radius_m), Plain("m"),
         Range("(0, 1e6]"), "... this radius (proportional to curvature)");
  t.Real("terrain.superelevation_max_deg", MEMBER(terrain.superelevation_max_deg), Plain("deg"),
         Range("[0, 10]"), "its cap");
  t.Real("terrain.superelevation_runoff_m", MEMBER(terrain.superelevation_runoff_m), Plain("m"),
         Range("(0, 1e4]"), "curvature averaged over this length");
  t.Real("terrain.min_wavelength_m", MEMBER(terrain.min_wavelength_m), Plain("m"),
         Range::CheckedByHand("[2 row spacings, 1e6]"),
         "shortest wavelength of every profile and field");
  t.Real("terrain.max_wavelength_m", MEMBER(terrain.max_wavelength_m), Plain("m"),
         Range::CheckedByHand("(min_wavelength_m, 1e7]"),
         "longest wavelength of the lane irregularities");
}

// The DR errors, the geo origin and the drives.
void AddErrorRows(common::OptionTable<Scenario>& t) {
  t.Real("errors.distance_scale_mean", MEMBER(errors.distance_scale_mean), common::kAsTyped,
         Range("(-0.1, 0.1)"), "distance scale error, mean");
  t.Real("errors.distance_scale_std", MEMBER(errors.distance_scale_std), common::kAsTyped,
         Range("[0, 0.05]"), "its per-run draw, std");
  t.Real("errors.heading_drift_deg_per_100m", MEMBER(errors.heading_drift_deg_per_100m),
         Plain("deg/100 m"), Range("[-10, 10]"), "constant heading drift");
  t.Real("errors.heading_bias_std_deg_per_100m", MEMBER(errors.heading_bias_std_deg_per_100m),
         Plain("deg/100 m"), Range("[0, 10]"), "Gauss-Markov heading-rate bias");
  t.Real("errors.heading_bias_correlation_m", MEMBER(errors.heading_bias_correlation_m), Plain("m"),
         Range("(0, 1e7]"), "its correlation length");
  t.Real("errors.angle_random_walk_deg_per_sqrt_h", MEMBER(errors.angle_random_walk_deg_per_sqrt_h),
         Plain("deg/sqrt(h)"), Range("[0, 100]"), "angle random walk of the heading (in time)");
  t.Real("errors.heading_jitter_deg", MEMBER(errors.heading_jitter_deg), Plain("deg"),
         Range("[0, 5]"), "amplitude at the wheel-circumference period");
  t.Real("errors.initial_heading_std_deg", MEMBER(errors.initial_heading_std_deg), Plain("deg"),
         Range("[0, 30]"), "error of row 0's absolute heading");
  t.Real("errors.heading_readout_std_deg", MEMBER(errors.heading_readout_std_deg), Plain("deg"),
         Range("[0, 5]"), "white noise on the recorded heading, per row (does not accumulate)");
  t.Real("errors.roll_slow_std_deg", MEMBER(errors.roll_slow_std_deg), Plain("deg"),
         Range("[0, 10]"), "slow roll error (Gauss-Markov along distance)");
  t.Real("errors.roll_slow_correlation_m", MEMBER(errors.roll_slow_correlation_m), Plain("m"),
         Range("(0, 1e7]"), "its correlation length");
  t.Real("errors.roll_fast_std_deg", MEMBER(errors.roll_fast_std_deg), Plain("deg"),
         Range("[0, 10]"), "fast roll error");
  t.Real("errors.roll_fast_correlation_m", MEMBER(errors.roll_fast_correlation_m), Plain("m"),
         Range("(0, 1e7]"), "its correlation length");
  t.Real("errors.roll_white_std_deg", MEMBER(errors.roll_white_std_deg), Plain("deg"),
         Range("[0, 10]"), "white roll error");
  t.Integer("errors.roll_lowpass_order", MEMBER(errors.roll_lowpass_order),
            Range::CheckedByHand("0 or even 2..8"),
            "Butterworth order of the roll low-pass (0: none)");
  t.Real("errors.roll_lowpass_cutoff_m", MEMBER(errors.roll_lowpass_cutoff_m), Plain("m"),
         Range::CheckedByHand("(2 row spacings, 1e6]"), "its cutoff wavelength");
  t.Section(
      "origin",
      [](common::Config& c, Scenario& s) { s.origin = common::ReadGeoOrigin(c, "origin"); },
      "deg, m",
      "`latitude_deg`, `longitude_deg` (WGS-84), `height_m`, `heading_deg` (of the local north "
      "axis, clockwise from true north): with them `simulate` writes `ground_truth.kml` / "
      "`.geojson`");
  t.Section("drives", ReadDrives, "",
            "the drives' own plans for `simulate --drives N`: `drives.K.legs`, `.laps`, "
            "`.reverse`, `.start_leg` for drive K = 2..64 (below)");
}

// The scenario keys, in reading order (the order of the effective scenario). The ranges are the
// simulator's (Scenario::Validate checks them again for library callers, and a test checks that
// both agree). Hand-written: the roads (named sections, each key falling back to
// network.road_defaults) and the legs (a list of phrases), and the rules that depend on another
// key (stop_max_s, the wavelengths, the low-pass), which Validate checks.
common::OptionTable<Scenario> MakeScenarioTable() {
  common::OptionTable<Scenario> t(ScenarioRangeMessage);
  AddScenarioRows(t);
  AddVehicleRows(t);
  AddTerrainRows(t);
  AddErrorRows(t);
  return t;
}

#undef MEMBER

}  // namespace

const common::OptionTable<Scenario>& ScenarioKeys() {
  static const common::OptionTable<Scenario> table = MakeScenarioTable();
  return table;
}

Scenario ReadScenario(common::Config* c, const std::string& default_name) {
  Scenario s;
  s.name = default_name;
  ScenarioKeys().Read(*c, &s);
  try {
    s.Validate();
  } catch (const common::ConfigError& error) {
    throw common::ConfigError(c->source() + ": " + error.what());
  }
  return s;
}

}  // namespace wheelslam::apps
