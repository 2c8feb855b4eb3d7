#include "simulation/scenario.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"

namespace wheelslam::simulation {
namespace {

std::string Text(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

// "key K: got V, expected RULE".
void Check(bool ok, const std::string& key, double value, const std::string& rule) {
  if (!ok) throw common::ConfigError("key " + key + ": got " + Text(value) + ", expected " + rule);
}

void CheckRange(const std::string& key, double value, double lo, double hi, bool lo_open,
                bool hi_open) {
  const bool ok = std::isfinite(value) && (lo_open ? value > lo : value >= lo) &&
                  (hi_open ? value < hi : value <= hi);
  Check(ok, key, value,
        std::string(lo_open ? "(" : "[") + Text(lo) + ", " + Text(hi) + (hi_open ? ")" : "]"));
}

void CheckPositive(const std::string& key, double value, double hi = 1e9) {
  CheckRange(key, value, 0.0, hi, true, false);
}
void CheckNonNegative(const std::string& key, double value, double hi = 1e9) {
  CheckRange(key, value, 0.0, hi, false, false);
}

void ValidateRoad(const RoadOptions& road) {
  const std::string prefix = "network.roads." + road.name + ".";
  const size_t min_points = road.closed ? 3 : 2;
  if (road.points.size() < min_points) {
    throw common::ConfigError("key " + prefix + "points: " + std::to_string(road.points.size()) +
                              " points, expected at least " + std::to_string(min_points) +
                              (road.closed ? " for a closed road" : ""));
  }
  for (size_t i = 0; i < road.points.size(); ++i) {
    const Eigen::Vector2d& p = road.points[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e6) {
      throw common::ConfigError("key " + prefix + "points: point " + std::to_string(i) +
                                " is not a finite (north, east) pair within 1000 km");
    }
    const size_t next = i + 1 < road.points.size() ? i + 1 : (road.closed ? 0 : i);
    if (next != i && (road.points[next] - p).norm() < 1.0) {
      throw common::ConfigError(
          "key " + prefix + "points: points " + std::to_string(i) + " and " + std::to_string(next) +
          " are " + Text((road.points[next] - p).norm()) + " m apart, expected at least 1 m");
    }
  }
  CheckPositive(prefix + "corner_radius_m", road.corner_radius_m, 1e5);
  for (size_t i = 0; i < road.point_radii.size(); ++i) {
    const double r = road.point_radii[i];
    if (!std::isnan(r) && !(r > 0.0 && r <= 1e5)) {
      throw common::ConfigError("key " + prefix + "points: point " + std::to_string(i) +
                                ": corner radius " + Text(r) + ", expected (0, 100000] m");
    }
  }
  CheckRange(prefix + "lanes", road.lanes, 1, 8, false, false);
  CheckRange(prefix + "lane_width_m", road.lane_width_m, 0.0, 20.0, true, false);
  CheckRange(prefix + "crown_offset_m", road.crown_offset_m, -100.0, 100.0, false, false);
  CheckRange(prefix + "crown_roll_deg", road.crown_roll_deg, -10.0, 10.0, false, false);
  CheckPositive(prefix + "crown_width_m", road.crown_width_m, 100.0);
}

// Each leg of a lap plan (plan.legs, or a drive's drives.K.legs): a known road, a legal
// direction and lane, a speed in range.
void ValidateLegs(const Scenario& sc, const std::string& list_key,
                  const std::vector<LegOptions>& legs) {
  for (size_t i = 0; i < legs.size(); ++i) {
    const LegOptions& leg = legs[i];
    const std::string key = list_key + "[" + std::to_string(i) + "]";
    const int road_index = sc.FindRoad(leg.road);
    if (road_index < 0) {
      std::string names;
      for (const RoadOptions& road : sc.roads) names += (names.empty() ? "" : ", ") + road.name;
      throw common::ConfigError("key " + key + ": '" + leg.text + "': unknown road '" + leg.road +
                                "' (roads: " + names + ")");
    }
    const RoadOptions& road = sc.roads[road_index];
    if (leg.reverse && road.one_way) {
      throw common::ConfigError("key " + key + ": '" + leg.text + "': road '" + road.name +
                                "' is one-way, it cannot be driven in reverse");
    }
    if (leg.lane != -1 && (leg.lane < 0 || leg.lane >= road.lanes)) {
      throw common::ConfigError("key " + key + ": '" + leg.text + "': lane " +
                                std::to_string(leg.lane) + " out of range, road '" + road.name +
                                "' has lanes 0.." + std::to_string(road.lanes - 1));
    }
    if (leg.lane >= 0 && !road.one_way) {
      const double y = (leg.lane - 0.5 * (road.lanes - 1)) * road.lane_width_m;
      if ((leg.reverse && y > 1e-9) || (!leg.reverse && y < -1e-9)) {
        throw common::ConfigError("key " + key + ": '" + leg.text + "': lane " +
                                  std::to_string(leg.lane) + " of two-way road '" + road.name +
                                  "' is driven " + (leg.reverse ? "forward" : "in reverse") +
                                  " (lanes right of the centre line go forward, left of it in "
                                  "reverse)");
      }
    }
    if (!std::isnan(leg.speed_mps))
      CheckRange(key + " speed", leg.speed_mps, 0.0, 50.0, true, false);
  }
}

// The drives' own plans: a drive number 2..kMaxDrives given once, their legs as plan.legs', laps
// as plan.laps', a start leg within the legs, no reverse drive on a one-way road.
void ValidateDrives(const Scenario& sc) {
  for (size_t i = 0; i < sc.drives.size(); ++i) {
    const DrivePlanOptions& d = sc.drives[i];
    const std::string key = "drives." + std::to_string(d.drive);
    Check(d.drive >= 2 && d.drive <= kMaxDrives, key, d.drive,
          "a drive number 2.." + std::to_string(kMaxDrives) +
              " (drive 1 drives the scenario's own plan)");
    for (size_t j = 0; j < i; ++j) {
      if (sc.drives[j].drive == d.drive) {
        throw common::ConfigError("key " + key + ": given twice");
      }
    }
    const std::vector<LegOptions>& legs = d.legs.empty() ? sc.plan.legs : d.legs;
    if (!d.legs.empty()) ValidateLegs(sc, key + ".legs", d.legs);
    if (d.laps) CheckRange(key + ".laps", *d.laps, 1, 1000, false, false);
    if (d.start_leg) {
      CheckRange(key + ".start_leg", *d.start_leg, 0, static_cast<double>(legs.size()) - 1.0,
                 false, false);
    }
    if (d.reverse.value_or(false)) {
      for (const LegOptions& leg : legs) {
        const int road = sc.FindRoad(leg.road);
        if (road >= 0 && sc.roads[road].one_way) {
          throw common::ConfigError("key " + key + ".reverse: road '" + leg.road +
                                    "' is one-way, it cannot be driven in reverse");
        }
      }
    }
  }
}

}  // namespace

int Scenario::FindRoad(const std::string& road_name) const {
  for (size_t i = 0; i < roads.size(); ++i) {
    if (roads[i].name == road_name) return static_cast<int>(i);
  }
  return -1;
}

void Scenario::Validate() const {
  CheckRange("simulation.start_time_s", start_time_s, -1e12, 1e12, false, false);
  CheckRange("simulation.row_spacing_m", row_spacing_m, 0.05, 5.0, false, false);
  if (roads.empty()) {
    throw common::ConfigError("key network.roads: no roads, expected at least one named road");
  }
  for (const RoadOptions& road : roads) ValidateRoad(road);

  CheckRange("plan.laps", plan.laps, 1, 1000, false, false);
  if (plan.legs.empty()) {
    throw common::ConfigError("key plan.legs: empty, expected at least one leg such as \"" +
                              roads.front().name + " forward\"");
  }
  ValidateLegs(*this, "plan.legs", plan.legs);
  CheckPositive("plan.junction_radius_m", plan.junction_radius_m, 1000.0);
  CheckPositive("plan.max_connector_m", plan.max_connector_m, 10000.0);
  CheckNonNegative("plan.lane_offset_std_m", plan.lane_offset_std_m, 10.0);
  CheckNonNegative("plan.lane_wander_std_m", plan.lane_wander_std_m, 10.0);
  CheckPositive("plan.lane_wander_correlation_m", plan.lane_wander_correlation_m, 1e6);
  CheckPositive("plan.lane_change_length_m", plan.lane_change_length_m, 1000.0);
  CheckNonNegative("plan.lane_changes_per_km", plan.lane_changes_per_km, 100.0);
  CheckNonNegative("plan.lap_offset_m", plan.lap_offset_m, 10.0);
  ValidateDrives(*this);
  if (frame_origin && !(frame_origin->allFinite() && frame_origin->cwiseAbs().maxCoeff() <= 1e7)) {
    throw common::ConfigError(
        "key simulation.frame_origin_m: expected a finite [north, east] within 10000 km");
  }

  CheckPositive("vehicle.speed_mps", vehicle.speed_mps, 50.0);
  CheckRange("vehicle.speed_variation", vehicle.speed_variation, 0.0, 0.5, false, true);
  CheckPositive("vehicle.speed_variation_correlation_m", vehicle.speed_variation_correlation_m,
                1e6);
  CheckPositive("vehicle.max_lateral_accel_mps2", vehicle.max_lateral_accel_mps2, 20.0);
  CheckPositive("vehicle.max_accel_mps2", vehicle.max_accel_mps2, 20.0);
  CheckPositive("vehicle.max_decel_mps2", vehicle.max_decel_mps2, 20.0);
  CheckPositive("vehicle.min_turn_radius_m", vehicle.min_turn_radius_m, 1000.0);
  CheckRange("vehicle.wheel_radius_m", vehicle.wheel_radius_m, 0.0, 2.0, true, false);
  CheckNonNegative("vehicle.stops_per_km", vehicle.stops_per_km, 100.0);
  CheckNonNegative("vehicle.stop_min_s", vehicle.stop_min_s, 3600.0);
  CheckRange("vehicle.stop_max_s", vehicle.stop_max_s, vehicle.stop_min_s, 3600.0, false, false);

  CheckNonNegative("terrain.crossfall_std_deg", terrain.crossfall_std_deg, 20.0);
  CheckPositive("terrain.crossfall_correlation_m", terrain.crossfall_correlation_m, 1e6);
  CheckNonNegative("terrain.lane_std_deg", terrain.lane_std_deg, 20.0);
  CheckPositive("terrain.lane_correlation_m", terrain.lane_correlation_m, 1e6);
  CheckNonNegative("terrain.bank_std_deg", terrain.bank_std_deg, 20.0);
  CheckPositive("terrain.bank_correlation_m", terrain.bank_correlation_m, 1e6);
  CheckRange("terrain.modes", terrain.modes, 16, 4096, false, false);
  CheckRange("terrain.superelevation_deg", terrain.superelevation_deg, 0.0, 10.0, false, false);
  CheckPositive("terrain.superelevation_radius_m", terrain.superelevation_radius_m, 1e6);
  CheckRange("terrain.superelevation_max_deg", terrain.superelevation_max_deg, 0.0, 10.0, false,
             false);
  CheckPositive("terrain.superelevation_runoff_m", terrain.superelevation_runoff_m, 1e4);
  CheckRange("terrain.min_wavelength_m", terrain.min_wavelength_m, 2.0 * row_spacing_m, 1e6, false,
             false);
  CheckRange("terrain.max_wavelength_m", terrain.max_wavelength_m, terrain.min_wavelength_m, 1e7,
             true, false);

  CheckRange("errors.distance_scale_mean", errors.distance_scale_mean, -0.1, 0.1, true, true);
  CheckRange("errors.distance_scale_std", errors.distance_scale_std, 0.0, 0.05, false, false);
  CheckRange("errors.heading_drift_deg_per_100m", errors.heading_drift_deg_per_100m, -10.0, 10.0,
             false, false);
  CheckNonNegative("errors.heading_bias_std_deg_per_100m", errors.heading_bias_std_deg_per_100m,
                   10.0);
  CheckPositive("errors.heading_bias_correlation_m", errors.heading_bias_correlation_m, 1e7);
  CheckNonNegative("errors.angle_random_walk_deg_per_sqrt_h",
                   errors.angle_random_walk_deg_per_sqrt_h, 100.0);
  CheckNonNegative("errors.heading_jitter_deg", errors.heading_jitter_deg, 5.0);
  CheckNonNegative("errors.initial_heading_std_deg", errors.initial_heading_std_deg, 30.0);
  CheckNonNegative("errors.heading_readout_std_deg", errors.heading_readout_std_deg, 5.0);
  CheckNonNegative("errors.roll_slow_std_deg", errors.roll_slow_std_deg, 10.0);
  CheckPositive("errors.roll_slow_correlation_m", errors.roll_slow_correlation_m, 1e7);
  CheckNonNegative("errors.roll_fast_std_deg", errors.roll_fast_std_deg, 10.0);
  CheckPositive("errors.roll_fast_correlation_m", errors.roll_fast_correlation_m, 1e7);
  CheckNonNegative("errors.roll_white_std_deg", errors.roll_white_std_deg, 10.0);
  const int order = errors.roll_lowpass_order;
  Check(order == 0 || (order >= 2 && order <= 8 && order % 2 == 0), "errors.roll_lowpass_order",
        order, "0 (no low-pass) or an even order 2..8");
  CheckRange("errors.roll_lowpass_cutoff_m", errors.roll_lowpass_cutoff_m, 2.0 * row_spacing_m, 1e6,
             true, false);

  // The slowest row (half the slowest cruise speed, the speed field's floor, after the longest
  // stop and a start from rest) must keep the angle random walk's 6 sigma, the read-out noise's
  // (an increment carries two draws) and the jitter within half the DR reader's
  // heading-increment limit (pi), the other half being the turn itself.
  double slowest = vehicle.speed_mps;
  for (const LegOptions& leg : plan.legs) {
    if (!std::isnan(leg.speed_mps)) slowest = std::min(slowest, leg.speed_mps);
  }
  const double row_time = row_spacing_m / (0.5 * slowest) + vehicle.stop_max_s +
                          std::sqrt(2.0 * row_spacing_m / vehicle.max_accel_mps2);
  const double arw = errors.angle_random_walk_deg_per_sqrt_h * common::kPi / 180.0 / 60.0;  // rad/sqrt(s)
  const double readout = errors.heading_readout_std_deg * common::kPi / 180.0;
  const double noise = 6.0 * arw * std::sqrt(row_time) + 6.0 * std::sqrt(2.0) * readout +
                       2.0 * errors.heading_jitter_deg * common::kPi / 180.0;
  if (!(noise < common::kPi / 2.0)) {
    throw common::ConfigError(
        "key vehicle.speed_mps: got " + Text(slowest) + ": a row every " + Text(row_time) +
        " s at worst, and errors.angle_random_walk_deg_per_sqrt_h = " +
        Text(errors.angle_random_walk_deg_per_sqrt_h) + ", errors.heading_readout_std_deg = " +
        Text(errors.heading_readout_std_deg) + " deg" +
        " would turn the heading by up to " + Text(noise) +
        " rad between rows (at most pi/2; pi is the DR file's limit): drive faster, stop shorter "
        "(vehicle.stop_max_s) or lower the random walk or the read-out noise");
  }
}

}  // namespace wheelslam::simulation
