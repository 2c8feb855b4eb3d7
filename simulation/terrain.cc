#include "simulation/terrain.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::simulation {
namespace {
enum Stream : uint64_t { kWorldNorth = 1, kWorldEast = 2, kRoad = 3, kLane = 4 };
constexpr uint64_t kTerrainSeedStream = 1;  // of the simulation seed
}  // namespace

uint64_t TerrainSeed(const Scenario& scenario) {
  return scenario.terrain.seed != 0 ? scenario.terrain.seed
                                    : common::HashCombine(scenario.seed, kTerrainSeedStream);
}

Terrain::Terrain(const Scenario& scenario, const std::vector<RoadGeometry>& roads, uint64_t seed)
    : scenario_(scenario), roads_(roads) {
  const TerrainOptions& t = scenario.terrain;
  const double bank = common::DegToRad(t.bank_std_deg);
  common::Rng rn(common::HashCombine(seed, kWorldNorth));
  common::Rng re(common::HashCombine(seed, kWorldEast));
  north_ = RandomField2d(&rn, bank, t.bank_correlation_m, t.min_wavelength_m, t.modes);
  east_ = RandomField2d(&re, bank, t.bank_correlation_m, t.min_wavelength_m, t.modes);
  for (size_t r = 0; r < roads.size(); ++r) {
    // Seeded by the road's name, so adding a road leaves the others' surfaces unchanged. The
    // profiles repeat with the road's length (a closed road's stations wrap round).
    const uint64_t name = HashName(scenario.roads[r].name);
    const double period = roads[r].length();
    common::Rng road_rng(common::HashCombine(seed, kRoad, name));
    // The cross-fall varies over the whole road (down to its first harmonic); the lane
    // irregularities only up to max_wavelength_m.
    crossfall_profiles_.emplace_back(&road_rng, common::DegToRad(t.crossfall_std_deg),
                                     t.crossfall_correlation_m, t.min_wavelength_m, period, period);
    std::vector<HarmonicProfile> lanes;
    for (int l = 0; l < scenario.roads[r].lanes; ++l) {
      common::Rng lane_rng(common::HashCombine(seed, kLane + static_cast<uint64_t>(l), name));
      lanes.emplace_back(&lane_rng, common::DegToRad(t.lane_std_deg), t.lane_correlation_m,
                         t.min_wavelength_m, t.max_wavelength_m, period);
    }
    lane_profiles_.push_back(std::move(lanes));
  }
}

double Terrain::World(const Eigen::Vector2d& p, double psi) const {
  return -std::sin(psi) * north_.Value(p) + std::cos(psi) * east_.Value(p);
}

double Terrain::Superelevation(const RoadPlace& place) const {
  const TerrainOptions& t = scenario_.terrain;
  if (t.superelevation_deg == 0.0) return 0.0;
  const RoadGeometry& geo = roads_[place.road];
  // Mean curvature over the run-off centred on the station (clamped at an open road's ends).
  double a = place.station - 0.5 * t.superelevation_runoff_m;
  double b = place.station + 0.5 * t.superelevation_runoff_m;
  if (!geo.closed()) {
    a = std::max(a, 0.0);
    b = std::min(b, geo.length());
  }
  if (b - a < 1e-6) return 0.0;
  const double kappa =
      common::WrapAngle(geo.At(b).heading - geo.At(a).heading) / (b - a) * place.direction;
  // Banked towards the inside: a right-hand curve (kappa > 0) tilts the vehicle right (negative).
  const double bank = std::clamp(t.superelevation_deg * t.superelevation_radius_m * kappa,
                                 -t.superelevation_max_deg, t.superelevation_max_deg);
  return -common::DegToRad(bank);
}

double Terrain::RoadTerms(const RoadPlace& place) const {
  if (place.road < 0) return 0.0;
  const RoadOptions& road = scenario_.roads[place.road];
  const double d = place.direction;
  // Cross-fall: falls away from the crown on both sides, steeper or flatter along the road.
  const double crossfall =
      common::DegToRad(road.crown_roll_deg) + crossfall_profiles_[place.road].Value(place.station);
  const double crown =
      crossfall * std::tanh(d * (place.lateral - road.crown_offset_m) / road.crown_width_m);
  // The lane profiles sit at the lane centres; between them the surface is interpolated.
  const std::vector<HarmonicProfile>& lanes = lane_profiles_[place.road];
  const double f = std::clamp(place.lateral / road.lane_width_m + 0.5 * (road.lanes - 1), 0.0,
                              static_cast<double>(road.lanes - 1));
  const int l0 = std::min(static_cast<int>(f), road.lanes - 1);
  const double w = f - l0;
  double lane = lanes[l0].Value(place.station);
  if (w > 0.0 && l0 + 1 < road.lanes)
    lane = (1.0 - w) * lane + w * lanes[l0 + 1].Value(place.station);
  return crown + Superelevation(place) + d * lane;
}

double Terrain::Roll(const Route& route, const PathSample& sample) const {
  const RoutePiece& piece = route.pieces[sample.piece];
  double road;
  if (piece.connector) {
    const double t = sample.station;
    road = (1.0 - t) * RoadTerms(piece.from) + t * RoadTerms(piece.to);
  } else {
    road = RoadTerms({piece.road, sample.station, sample.lateral, piece.direction});
  }
  return World(sample.position, sample.heading) + road;
}

}  // namespace wheelslam::simulation
