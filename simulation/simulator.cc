#include "simulation/simulator.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"
#include "common/dr_io.h"
#include "common/error.h"
#include "common/random.h"
#include "simulation/butterworth.h"
#include "simulation/random_field.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "simulation/speed_profile.h"
#include "simulation/terrain.h"

namespace wheelslam::simulation {
namespace {

// Streams of the error model's draws (combined with the simulation seed).
enum Stream : uint64_t {
  kScale = 20,
  kHeadingBias = 21,
  kAngleRandomWalk = 22,
  kJitter = 23,
  kInitialHeading = 24,
  kRollSlow = 25,
  kRollFast = 26,
  kRollWhite = 27,
  kHeadingReadout = 28,
};

// Interpolates the route at arc length s: sample index j with s_j <= s < s_j+1, fraction f.
void Locate(const Route& route, double s, size_t* j, double* f) {
  const std::vector<PathSample>& p = route.samples;
  auto it = std::upper_bound(p.begin(), p.end(), s,
                             [](double value, const PathSample& q) { return value < q.s; });
  size_t k = it == p.begin() ? 0 : static_cast<size_t>(it - p.begin()) - 1;
  if (k + 1 >= p.size()) k = p.size() - 2;
  *j = k;
  *f = std::clamp((s - p[k].s) / (p[k + 1].s - p[k].s), 0.0, 1.0);
}

}  // namespace

SimulationResult Simulate(const Scenario& sc, const SimulationProgress& progress) {
  const auto tell = [&progress](const char* stage, double fraction) {
    if (progress) progress(stage, fraction);
  };
  sc.Validate();
  tell("road geometry", 0.0);
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& road : sc.roads) roads.emplace_back(road);
  tell("route", 0.0);
  const Route route = BuildRoute(sc, roads, sc.seed);
  tell("timing", 0.0);
  const RouteTiming timing = TimeRoute(route, sc.vehicle, sc.start_time_s, sc.seed);
  tell("terrain", 0.0);
  const Terrain terrain(sc, roads, TerrainSeed(sc));
  const ErrorModelOptions& e = sc.errors;

  SimulationResult result;
  common::Rng scale_rng(common::HashCombine(sc.seed, kScale));
  result.distance_scale_error = e.distance_scale_mean + e.distance_scale_std * scale_rng.Normal();
  result.true_length_m = route.length_m();
  result.stops = timing.stops;
  result.lane_changes = route.lane_changes;
  result.laps = sc.plan.laps;
  for (const PathSample& s : route.samples) {
    const RoutePiece& piece = route.pieces[s.piece];
    if (piece.lap == 0) result.lap_length_m = s.s;
  }

  // Rows every row_spacing_m of measured distance: measured = true * (1 + scale error).
  const double spacing = sc.row_spacing_m;
  const double true_step = spacing / (1.0 + result.distance_scale_error);
  const int rows = static_cast<int>(std::floor(route.length_m() / true_step)) + 1;
  if (rows < 2) {
    throw common::ConfigError("key plan.legs: the route is " + std::to_string(route.length_m()) +
                              " m long, shorter than one row");
  }
  result.start_position = route.samples.front().position;
  const Eigen::Vector2d origin = sc.frame_origin.value_or(result.start_position);
  std::vector<double> heading(rows), bank(rows), time(rows), s_true(rows);
  result.truth.resize(rows);
  const int rows_per_percent = std::max(1, rows / 100);
  for (int i = 0; i < rows; ++i) {
    if (i % rows_per_percent == 0) tell("rows", static_cast<double>(i) / rows);
    const double s = i * true_step;
    size_t j;
    double f;
    Locate(route, s, &j, &f);
    const PathSample& a = route.samples[j];
    const PathSample& b = route.samples[j + 1];
    PathSample q = f < 0.5 ? a : b;  // road context from the nearer sample
    q.position = a.position + f * (b.position - a.position);
    q.heading = a.heading + f * (b.heading - a.heading);
    if (a.piece == b.piece) {
      q.station = a.station + f * (b.station - a.station);
      q.lateral = a.lateral + f * (b.lateral - a.lateral);
      // A closed road's station wraps between the two samples: keep the nearer one's.
      if (std::abs(b.station - a.station) > 1.0) q.station = f < 0.5 ? a.station : b.station;
    }
    s_true[i] = s;
    heading[i] = q.heading;
    bank[i] = terrain.Roll(route, q);
    time[i] = timing.TimeAt(route, s);
    TruthRow& t = result.truth[i];
    t.time = time[i];
    t.north = q.position.x() - origin.x();
    t.east = q.position.y() - origin.y();
    t.heading = common::WrapAngle(q.heading);
    t.bank = bank[i];
    t.distance = i == 0 ? 0.0 : true_step;
  }
  result.duration_s = time.back() - time.front();

  // Heading error: drift and Gauss-Markov bias along distance, random walk in time, jitter with
  // the wheel's turn, white read-out noise.
  std::vector<double> heading_error(rows, 0.0);
  {
    const double per_m = common::DegToRad(1.0) / 100.0;
    common::Rng bias_rng(common::HashCombine(sc.seed, kHeadingBias));
    const std::vector<double> bias =
        GaussMarkovSequence(&bias_rng, rows, true_step, e.heading_bias_std_deg_per_100m * per_m,
                            e.heading_bias_correlation_m);
    common::Rng arw_rng(common::HashCombine(sc.seed, kAngleRandomWalk));
    const double arw = common::DegToRad(e.angle_random_walk_deg_per_sqrt_h) / 60.0;  // rad/sqrt(s)
    common::Rng jitter_rng(common::HashCombine(sc.seed, kJitter));
    const double jitter_phase = common::kTwoPi * jitter_rng.Uniform();
    const double circumference = common::kTwoPi * sc.vehicle.wheel_radius_m;
    const double jitter = common::DegToRad(e.heading_jitter_deg);
    auto jitter_at = [&](double s) {
      return jitter * std::sin(common::kTwoPi * s / circumference + jitter_phase);
    };
    common::Rng initial_rng(common::HashCombine(sc.seed, kInitialHeading));
    double accumulated = common::DegToRad(e.initial_heading_std_deg) * initial_rng.Normal();
    heading_error[0] = accumulated + jitter_at(0.0);
    for (int i = 1; i < rows; ++i) {
      accumulated += (e.heading_drift_deg_per_100m * per_m + bias[i]) * true_step;
      accumulated += arw * std::sqrt(std::max(0.0, time[i] - time[i - 1])) * arw_rng.Normal();
      heading_error[i] = accumulated + jitter_at(s_true[i]);
    }
    // The read-out: white noise on the heading as written, row 0's absolute heading included;
    // it does not enter `accumulated`, so it never grows with distance.
    common::Rng readout_rng(common::HashCombine(sc.seed, kHeadingReadout));
    const double readout = common::DegToRad(e.heading_readout_std_deg);
    if (readout > 0.0) {
      for (int i = 0; i < rows; ++i) heading_error[i] += readout * readout_rng.Normal();
    }
  }

  // Roll: terrain + slow and fast Gauss-Markov + white errors, then the zero-phase low-pass.
  std::vector<double> roll(rows);
  {
    common::Rng slow_rng(common::HashCombine(sc.seed, kRollSlow));
    common::Rng fast_rng(common::HashCombine(sc.seed, kRollFast));
    common::Rng white_rng(common::HashCombine(sc.seed, kRollWhite));
    const std::vector<double> slow =
        GaussMarkovSequence(&slow_rng, rows, true_step, common::DegToRad(e.roll_slow_std_deg),
                            e.roll_slow_correlation_m);
    const std::vector<double> fast =
        GaussMarkovSequence(&fast_rng, rows, true_step, common::DegToRad(e.roll_fast_std_deg),
                            e.roll_fast_correlation_m);
    const double white = common::DegToRad(e.roll_white_std_deg);
    for (int i = 0; i < rows; ++i)
      roll[i] = bank[i] + slow[i] + fast[i] + white * white_rng.Normal();
    if (e.roll_lowpass_order > 0) {
      // Rows are spaced by measured distance; the cutoff is a wavelength of that distance.
      const double cutoff = 2.0 * spacing / e.roll_lowpass_cutoff_m;  // fraction of Nyquist
      roll = SosFiltFilt(ButterworthLowPass(e.roll_lowpass_order, cutoff), roll);
    }
  }

  result.dr.resize(rows);
  for (int i = 0; i < rows; ++i) {
    common::DrRow& r = result.dr[i];
    r.time = time[i];
    r.roll = roll[i];
    if (i == 0) {
      r.distance = 0.0;
      r.heading_increment =
          common::WrapAngle(heading[0] + heading_error[0]);  // absolute, as the real file
    } else {
      r.distance = spacing;
      r.heading_increment =
          (heading[i] - heading[i - 1]) + (heading_error[i] - heading_error[i - 1]);
    }
  }
  common::ValidateDrRows(result.dr, "simulated scenario " + sc.name);
  tell("rows", 1.0);
  return result;
}

}  // namespace wheelslam::simulation
