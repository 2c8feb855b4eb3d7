// The scenario of a simulated Wheel-INS run: road network, lap plan, vehicle, terrain and the
// Wheel-INS error model, as plain options structs (apps/simulation_options.cc maps YAML keys to
// them; nothing here knows about YAML). Every field documents its unit and valid range, and each
// Validate() throws common::ConfigError naming the dotted scenario key, the value and the rule.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/geodetic.h"

namespace wheelslam::simulation {

/// One road of the network: a polyline whose interior corners are rounded by circular arcs
/// (lines and arcs), with lanes and a crowned cross-section. The road's reference direction runs
/// from the first point to the last; "right" is to the right of that direction.
struct RoadOptions {
  std::string name;
  /// Vertices (north, east) [m]; at least 2 (3 for a closed road), consecutive points >= 1 m apart.
  std::vector<Eigen::Vector2d> points;
  /// Per-vertex corner radius [m] (written as a third number, [north, east, radius]); NaN or
  /// absent = corner_radius_m. Same length as points when given.
  std::vector<double> point_radii;
  /// Closed loop: the last point joins the first and every vertex is rounded (circuits).
  bool closed = false;
  /// Radius of the arc rounding each corner [m], > 0; shrunk where the segments are too short.
  double corner_radius_m = 20.0;
  /// Number of lanes, 1..8; lane i (0 = leftmost) is centred (i - (lanes-1)/2) * lane_width_m
  /// to the right of the centre line.
  int lanes = 1;
  /// Lane width [m], (0, 20].
  double lane_width_m = 3.5;
  /// One-way road: every lane is driven in the reference direction. Otherwise lanes right of the
  /// centre line are driven forward, lanes left of it in reverse, a centre lane both ways.
  bool one_way = false;
  /// Lateral position of the crown (the ridge the surface falls away from) [m], + = right of the
  /// centre line; beyond the road edge it is a single cross-fall. |.| <= 100.
  double crown_offset_m = 0.0;
  /// Roll the wheel feels from the cross-fall when the crown is on the vehicle's left [deg]
  /// (Wheel-INS sign: the road falling away to the right reads negative). |.| <= 10.
  double crown_roll_deg = -1.6;
  /// Width over which the cross-fall turns over at the crown (tanh scale) [m], > 0.
  double crown_width_m = 0.5;
};

/// One leg of the lap plan: drive `road` from station `from_m` to `to_m` in one direction.
struct LegOptions {
  std::string text;      ///< the leg as written, for error messages
  std::string road;      ///< a road name of the network
  bool reverse = false;  ///< drive against the road's reference direction
  int lane = -1;  ///< starting lane (0 = leftmost); -1 = the rightmost lane legal for the direction
  /// Start and end stations along the road's reference direction [m], NaN = the road's end
  /// (forward: 0 .. length; reverse: length .. 0). On a closed road a forward leg may wrap.
  double from_m = std::numeric_limits<double>::quiet_NaN();
  double to_m = std::numeric_limits<double>::quiet_NaN();
  double speed_mps =
      std::numeric_limits<double>::quiet_NaN();  ///< cruise speed here, NaN = vehicle's
};

/// The lap plan: the legs of one lap, driven `laps` times; consecutive legs (and the last leg and
/// the first of the next lap) are joined by generated connectors (U-turns, junction turns).
struct PlanOptions {
  int laps = 1;                  ///< number of laps, 1..1000
  std::vector<LegOptions> legs;  ///< legs of one lap, at least 1
  /// Radius of the turn at a junction where one leg ends where the next starts with another
  /// heading [m], > 0: both legs are trimmed so that a rounded turn joins them.
  double junction_radius_m = 8.0;
  /// Largest gap a connector may bridge between two legs [m], > 0 (catches plan mistakes).
  double max_connector_m = 60.0;
  /// Lateral offset of the vehicle within its lane, drawn anew for every leg driven [m], std >= 0.
  double lane_offset_std_m = 0.3;
  /// Slow lateral wander within the lane [m], std >= 0, Gauss-Markov along distance.
  double lane_wander_std_m = 0.15;
  double lane_wander_correlation_m = 100.0;  ///< [m], > 0
  /// Distance over which a new lane offset (or a lane change) is blended in [m], > 0.
  double lane_change_length_m = 40.0;
  /// Rate of random lane changes on roads with several lanes for the direction [1/km], >= 0.
  double lane_changes_per_km = 0.0;
  /// Lateral offset between laps [m], [0, 10]: every lap is driven on its own line, a constant
  /// offset drawn uniformly in +-lap_offset_m / 2 for the whole lap (added to the per-leg offset,
  /// blended in like it), so two laps' lines differ by up to lap_offset_m. A driver keeps the
  /// lane but not the line; 0 (the default) draws nothing.
  double lap_offset_m = 0.0;
};

/// The vehicle: speed profile and wheel.
struct VehicleOptions {
  double speed_mps = 6.0;  ///< cruise speed [m/s], (0, 50]
  /// Relative variation of the cruise speed (Gauss-Markov along distance), std in [0, 0.5).
  double speed_variation = 0.08;
  double speed_variation_correlation_m = 150.0;  ///< [m], > 0
  double max_lateral_accel_mps2 = 2.0;  ///< curvature limit v^2 |kappa| <= this [m/s^2], > 0
  double max_accel_mps2 = 1.0;          ///< [m/s^2], > 0
  double max_decel_mps2 = 1.5;          ///< [m/s^2], > 0
  /// Smallest turning radius the path may have [m], > 0 (a tighter connector is a plan error).
  double min_turn_radius_m = 3.0;
  double wheel_radius_m = 0.32;  ///< radius of the wheel carrying the IMU [m], (0, 2]
  double stops_per_km = 0.0;     ///< occasional stops, mean rate [1/km], >= 0
  double stop_min_s = 5.0;       ///< stop duration drawn uniformly in [min, max] [s], >= 0
  double stop_max_s = 30.0;
};

/// The road surface's bank (what the wheel's roll reads besides the sensor errors):
///   roll = (crown_roll_deg + cross-fall profile(station)) * sign of the side of the crown
///        + superelevation(curvature) + direction * lane profile + world field on the right.
/// The cross-fall keeps its sign when a road is driven the other way in the other lane (both
/// carriageways fall away from the crown), the other terms flip: in the real Seq. 1 file the part
/// the two directions share has a std of 0.52 deg and the opposite part 0.34 deg.
struct TerrainOptions {
  /// Seed of the terrain; 0 = derived from the simulation seed (a new world per seed; see
  /// TerrainSeed in terrain.h). Any 64-bit value, so that a derived seed can be pinned.
  uint64_t seed = 0;
  /// Cross-fall profile: how the cross-fall varies along each road (shared by its lanes, read
  /// with the same sign from both directions), exponential correlation along the road [deg, m]:
  /// std >= 0, length > 0. Fixed-amplitude harmonics (HarmonicProfile).
  double crossfall_std_deg = 0.5;
  double crossfall_correlation_m = 500.0;
  /// Lane profile: the bank irregularities of each lane (interpolated across lanes), read with
  /// the opposite sign from the other direction [deg, m].
  double lane_std_deg = 0.17;
  double lane_correlation_m = 25.0;
  /// World field: a lateral-slope vector field over the plane (consistent where roads cross),
  /// exponential correlation along any line [deg, m].
  double bank_std_deg = 0.1;
  double bank_correlation_m = 50.0;
  int modes = 256;  ///< random Fourier modes per world-field component, 16..4096
  /// Superelevation: curves are banked towards their inside, superelevation_deg at
  /// superelevation_radius_m, proportional to the curvature, capped at superelevation_max_deg,
  /// with the curvature averaged over superelevation_runoff_m of road (the run-off).
  /// (In the real Seq. 1 file the part of the roll that flips with the direction is about
  /// +-0.4 deg in its bends of ~120-170 m radius; with the other defaults this reproduces the
  /// file's roll std, autocorrelation and opposite-direction correlation.)
  double superelevation_deg = 0.75;        ///< [deg], [0, 10]
  double superelevation_radius_m = 120.0;  ///< [m], > 0
  double superelevation_max_deg = 3.0;     ///< [deg], [0, 10]
  double superelevation_runoff_m = 100.0;  ///< [m], > 0
  /// Shortest wavelength of the profiles and the world field [m], >= 2 row spacings.
  double min_wavelength_m = 4.0;
  /// Longest wavelength of the lane profiles [m], > min_wavelength_m (the cross-fall profile
  /// spans the whole road: its slow changes are what both directions share).
  double max_wavelength_m = 200.0;
};

/// The Wheel-INS dead-reckoning error model (defaults from the real Seq. 1 file and the paper).
struct ErrorModelOptions {
  double distance_scale_mean = 0.0;   ///< distance scale error, mean [-], |.| < 0.1
  double distance_scale_std = 0.005;  ///< per-run draw, std [-], [0, 0.05]
  /// Constant heading drift along distance [deg per 100 m], |.| <= 10.
  double heading_drift_deg_per_100m = -0.23;
  /// Gauss-Markov heading-rate bias along distance: std [deg per 100 m] >= 0, length [m] > 0.
  double heading_bias_std_deg_per_100m = 0.3;
  double heading_bias_correlation_m = 300.0;
  /// Angle random walk of the heading, in time [deg/sqrt(h)], >= 0 (ICM20602: 0.24).
  double angle_random_walk_deg_per_sqrt_h = 0.24;
  /// Amplitude of the heading oscillation with the wheel's turn (period = wheel circumference)
  /// [deg], >= 0.
  double heading_jitter_deg = 0.07;
  double initial_heading_std_deg = 0.0;  ///< error of row 0's absolute heading, std [deg], >= 0
  /// White noise on the heading Wheel-INS writes, per row, std [deg], [0, 5]: a read-out error
  /// that does not accumulate (row i's recorded heading is off by w_i, so its increment carries
  /// w_i - w_(i-1)); 0 (the default) adds nothing.
  double heading_readout_std_deg = 0.0;
  /// Roll errors: slow and fast Gauss-Markov along distance [deg, m], and white [deg]. The real
  /// file's consecutive laps differ by 0.215 deg (slow part 0.14 deg), which 0.12 / 0.10 give.
  double roll_slow_std_deg = 0.12;
  double roll_slow_correlation_m = 150.0;
  double roll_fast_std_deg = 0.10;
  double roll_fast_correlation_m = 15.0;
  double roll_white_std_deg = 0.03;
  /// The low-pass the real file had: Butterworth of this order (0 = none, even, 2..8), run forward
  /// and backward, cutoff at this wavelength of travelled distance [m], > 2 row spacings.
  int roll_lowpass_order = 4;
  double roll_lowpass_cutoff_m = 25.0;
};

/// The most drives a multi-drive world holds (`wheelslam simulate --drives N`).
constexpr int kMaxDrives = 64;

/// A drive's own lap plan in a multi-drive world (the scenario's `drives.K` section): what it
/// changes of the default plan of drive K (simulation/drives.h). Unused by Simulate itself.
struct DrivePlanOptions {
  int drive = 2;  ///< K, 2..kMaxDrives (drive 1 drives the scenario's own plan)
  /// The legs of one lap (as plan.legs); empty = the scenario's plan.legs.
  std::vector<LegOptions> legs;
  std::optional<int> laps;       ///< [1, 1000]; absent = plan.laps
  std::optional<bool> reverse;   ///< drive the legs the other way; absent = the default
  std::optional<int> start_leg;  ///< the leg it starts at, 0-based; absent = the default
};

struct Scenario {
  std::string name = "scenario";
  std::string description;
  uint64_t seed = 1;           ///< simulation seed (independent of the filter's seed)
  double start_time_s = 0.0;   ///< time of row 0 [s], finite
  double row_spacing_m = 0.5;  ///< measured distance between DR rows [m], [0.05, 5]
  std::vector<RoadOptions> roads;
  PlanOptions plan;
  VehicleOptions vehicle;
  TerrainOptions terrain;
  ErrorModelOptions errors;
  /// Where the start sits on the earth (the `origin` section): `simulate` then also writes the
  /// ground truth as KML and GeoJSON. Not used by the simulation itself.
  std::optional<common::GeoOrigin> origin;
  /// The point of the network frame (north, east) [m] the ground truth is measured from; absent
  /// = the drive's start point. A multi-drive world puts every drive in drive 1's frame with it.
  std::optional<Eigen::Vector2d> frame_origin;
  /// The drives' own plans of a multi-drive world (`drives` section), by drive number.
  std::vector<DrivePlanOptions> drives;

  /// Checks every field (not the geometry, which Simulate() checks as it builds the route).
  void Validate() const;
  /// Index of the road called `name`, or -1.
  int FindRoad(const std::string& name) const;
};

}  // namespace wheelslam::simulation
