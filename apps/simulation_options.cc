#include "apps/simulation_options.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "common/geo_options.h"
#include "common/error.h"
#include "simulation/kml_route.h"

namespace wheelslam::apps {
namespace {

using simulation::LegOptions;
using simulation::RoadOptions;
using simulation::Scenario;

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
    for (size_t c = 0; ok && c < item.size(); ++c) {
      const YAML::Node value = item[c];
      ok = value.IsScalar();
      if (ok) {
        try {
          size_t used = 0;
          const std::string text = value.Scalar();
          v[c] = std::stod(text, &used);
          ok = used == text.size() && std::isfinite(v[c]);
        } catch (const std::exception&) {
          ok = false;
        }
      }
    }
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

}  // namespace

Scenario ReadScenario(common::Config* c, const std::string& default_name) {
  Scenario s;
  s.name = c->GetString("simulation.name", default_name);
  s.description = c->GetString("simulation.description", "");
  const int seed = c->GetInt("simulation.seed", static_cast<int>(s.seed));
  if (seed < 0) c->Fail("simulation.seed", "got " + std::to_string(seed) + ", expected >= 0");
  s.seed = static_cast<uint64_t>(seed);
  s.start_time_s = c->GetDouble("simulation.start_time_s", s.start_time_s);
  s.row_spacing_m = c->GetDouble("simulation.row_spacing_m", s.row_spacing_m);

  if (c->Has("network.roads") && c->SectionKeys("network.roads").empty()) {
    c->Fail("network.roads",
            "expected a section of named roads, e.g. roads: {main: {points: ...}}");
  }
  for (const std::string& name : c->SectionKeys("network.roads"))
    s.roads.push_back(ReadRoad(c, name));
  // network.road_defaults keys are read by ReadRoad where present; a misspelt one is never read
  // and so is reported by CheckAllKeysUsed().

  simulation::PlanOptions& plan = s.plan;
  plan.laps = c->GetInt("plan.laps", plan.laps);
  if (const std::optional<YAML::Node> legs = c->GetList("plan.legs")) {
    for (size_t i = 0; i < legs->size(); ++i) {
      const std::string key = "plan.legs[" + std::to_string(i) + "]";
      if (!(*legs)[i].IsScalar()) c->Fail(key, "expected a string \"ROAD [forward|reverse] ...\"");
      plan.legs.push_back(ParseLeg(*c, key, (*legs)[i].Scalar()));
    }
  }
  plan.junction_radius_m = c->GetDouble("plan.junction_radius_m", plan.junction_radius_m);
  plan.max_connector_m = c->GetDouble("plan.max_connector_m", plan.max_connector_m);
  plan.lane_offset_std_m = c->GetDouble("plan.lane_offset_std_m", plan.lane_offset_std_m);
  plan.lane_wander_std_m = c->GetDouble("plan.lane_wander_std_m", plan.lane_wander_std_m);
  plan.lane_wander_correlation_m =
      c->GetDouble("plan.lane_wander_correlation_m", plan.lane_wander_correlation_m);
  plan.lane_change_length_m = c->GetDouble("plan.lane_change_length_m", plan.lane_change_length_m);
  plan.lane_changes_per_km = c->GetDouble("plan.lane_changes_per_km", plan.lane_changes_per_km);

  simulation::VehicleOptions& v = s.vehicle;
  v.speed_mps = c->GetDouble("vehicle.speed_mps", v.speed_mps);
  v.speed_variation = c->GetDouble("vehicle.speed_variation", v.speed_variation);
  v.speed_variation_correlation_m =
      c->GetDouble("vehicle.speed_variation_correlation_m", v.speed_variation_correlation_m);
  v.max_lateral_accel_mps2 =
      c->GetDouble("vehicle.max_lateral_accel_mps2", v.max_lateral_accel_mps2);
  v.max_accel_mps2 = c->GetDouble("vehicle.max_accel_mps2", v.max_accel_mps2);
  v.max_decel_mps2 = c->GetDouble("vehicle.max_decel_mps2", v.max_decel_mps2);
  v.min_turn_radius_m = c->GetDouble("vehicle.min_turn_radius_m", v.min_turn_radius_m);
  v.wheel_radius_m = c->GetDouble("vehicle.wheel_radius_m", v.wheel_radius_m);
  v.stops_per_km = c->GetDouble("vehicle.stops_per_km", v.stops_per_km);
  v.stop_min_s = c->GetDouble("vehicle.stop_min_s", v.stop_min_s);
  v.stop_max_s = c->GetDouble("vehicle.stop_max_s", v.stop_max_s);

  simulation::TerrainOptions& t = s.terrain;
  t.seed = c->GetInt("terrain.seed", static_cast<int>(t.seed));
  t.crossfall_std_deg = c->GetDouble("terrain.crossfall_std_deg", t.crossfall_std_deg);
  t.crossfall_correlation_m =
      c->GetDouble("terrain.crossfall_correlation_m", t.crossfall_correlation_m);
  t.lane_std_deg = c->GetDouble("terrain.lane_std_deg", t.lane_std_deg);
  t.lane_correlation_m = c->GetDouble("terrain.lane_correlation_m", t.lane_correlation_m);
  t.bank_std_deg = c->GetDouble("terrain.bank_std_deg", t.bank_std_deg);
  t.bank_correlation_m = c->GetDouble("terrain.bank_correlation_m", t.bank_correlation_m);
  t.modes = c->GetInt("terrain.modes", t.modes);
  t.superelevation_deg = c->GetDouble("terrain.superelevation_deg", t.superelevation_deg);
  t.superelevation_radius_m =
      c->GetDouble("terrain.superelevation_radius_m", t.superelevation_radius_m);
  t.superelevation_max_deg =
      c->GetDouble("terrain.superelevation_max_deg", t.superelevation_max_deg);
  t.superelevation_runoff_m =
      c->GetDouble("terrain.superelevation_runoff_m", t.superelevation_runoff_m);
  t.min_wavelength_m = c->GetDouble("terrain.min_wavelength_m", t.min_wavelength_m);
  t.max_wavelength_m = c->GetDouble("terrain.max_wavelength_m", t.max_wavelength_m);

  simulation::ErrorModelOptions& e = s.errors;
  e.distance_scale_mean = c->GetDouble("errors.distance_scale_mean", e.distance_scale_mean);
  e.distance_scale_std = c->GetDouble("errors.distance_scale_std", e.distance_scale_std);
  e.heading_drift_deg_per_100m =
      c->GetDouble("errors.heading_drift_deg_per_100m", e.heading_drift_deg_per_100m);
  e.heading_bias_std_deg_per_100m =
      c->GetDouble("errors.heading_bias_std_deg_per_100m", e.heading_bias_std_deg_per_100m);
  e.heading_bias_correlation_m =
      c->GetDouble("errors.heading_bias_correlation_m", e.heading_bias_correlation_m);
  e.angle_random_walk_deg_per_sqrt_h =
      c->GetDouble("errors.angle_random_walk_deg_per_sqrt_h", e.angle_random_walk_deg_per_sqrt_h);
  e.heading_jitter_deg = c->GetDouble("errors.heading_jitter_deg", e.heading_jitter_deg);
  e.initial_heading_std_deg =
      c->GetDouble("errors.initial_heading_std_deg", e.initial_heading_std_deg);
  e.roll_slow_std_deg = c->GetDouble("errors.roll_slow_std_deg", e.roll_slow_std_deg);
  e.roll_slow_correlation_m =
      c->GetDouble("errors.roll_slow_correlation_m", e.roll_slow_correlation_m);
  e.roll_fast_std_deg = c->GetDouble("errors.roll_fast_std_deg", e.roll_fast_std_deg);
  e.roll_fast_correlation_m =
      c->GetDouble("errors.roll_fast_correlation_m", e.roll_fast_correlation_m);
  e.roll_white_std_deg = c->GetDouble("errors.roll_white_std_deg", e.roll_white_std_deg);
  e.roll_lowpass_order = c->GetInt("errors.roll_lowpass_order", e.roll_lowpass_order);
  e.roll_lowpass_cutoff_m = c->GetDouble("errors.roll_lowpass_cutoff_m", e.roll_lowpass_cutoff_m);

  s.origin = common::ReadGeoOrigin(*c, "origin");

  try {
    s.Validate();
  } catch (const common::ConfigError& error) {
    throw common::ConfigError(c->source() + ": " + error.what());
  }
  return s;
}

}  // namespace wheelslam::apps
