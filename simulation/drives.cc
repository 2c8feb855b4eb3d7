#include "simulation/drives.h"

#include <cmath>
#include <utility>

#include "common/error.h"
#include "common/random.h"
#include "common/trajectory_io.h"
#include "simulation/road_geometry.h"
#include "simulation/route.h"
#include "simulation/terrain.h"

namespace wheelslam::simulation {
namespace {

constexpr uint64_t kDriveSeedStream = 60;  // of the scenario seed, with the drive number

const DrivePlanOptions* OwnPlan(const Scenario& sc, int drive) {
  for (const DrivePlanOptions& d : sc.drives) {
    if (d.drive == drive) return &d;
  }
  return nullptr;
}

// A plan of one leg round a whole closed road, forward: it may start anywhere on the road.
bool WholeClosedRoad(const Scenario& sc, const std::vector<LegOptions>& legs) {
  if (legs.size() != 1) return false;
  const int road = sc.FindRoad(legs.front().road);
  return road >= 0 && sc.roads[road].closed && std::isnan(legs.front().from_m) &&
         std::isnan(legs.front().to_m);
}

// Whether the scenario's route can be built with its draws (BuildRoute throws ConfigError for a
// plan that does not drive).
bool Drives(const Scenario& sc) {
  std::vector<RoadGeometry> roads;
  for (const RoadOptions& road : sc.roads) roads.emplace_back(road);
  try {
    BuildRoute(sc, roads, sc.seed);
  } catch (const common::ConfigError&) {
    return false;
  }
  return true;
}

}  // namespace

uint64_t DriveSeed(uint64_t scenario_seed, int drive) {
  if (drive == 1) return scenario_seed;
  constexpr uint64_t kMax = (uint64_t{1} << 31) - 1;
  return 1 + common::HashCombine(scenario_seed, kDriveSeedStream, static_cast<uint64_t>(drive)) %
                 kMax;
}

bool TwoWay(const Scenario& sc, const std::vector<LegOptions>& legs) {
  for (const LegOptions& leg : legs) {
    const int road = sc.FindRoad(leg.road);
    if (road < 0 || sc.roads[road].one_way) return false;
  }
  return true;
}

std::vector<LegOptions> ReverseLegs(const Scenario& sc, const std::vector<LegOptions>& legs) {
  std::vector<LegOptions> reversed(legs.rbegin(), legs.rend());
  for (LegOptions& leg : reversed) {
    leg.reverse = !leg.reverse;
    std::swap(leg.from_m, leg.to_m);
    const int road = sc.FindRoad(leg.road);
    if (leg.lane >= 0 && road >= 0) leg.lane = sc.roads[road].lanes - 1 - leg.lane;
    leg.text = LegPhrase(leg);
  }
  return reversed;
}

std::string LegPhrase(const LegOptions& leg) {
  std::string text = leg.road + (leg.reverse ? " reverse" : " forward");
  if (leg.lane >= 0) text += " lane=" + std::to_string(leg.lane);
  if (!std::isnan(leg.from_m)) text += " from=" + common::ShortestText(leg.from_m);
  if (!std::isnan(leg.to_m)) text += " to=" + common::ShortestText(leg.to_m);
  if (!std::isnan(leg.speed_mps)) text += " speed=" + common::ShortestText(leg.speed_mps);
  return text;
}

DrivePlan PlanOfDrive(const Scenario& sc, int drive, int drives, bool default_reverse) {
  const DrivePlanOptions* own = OwnPlan(sc, drive);
  DrivePlan plan;
  // A drive's own legs are driven as written unless its section says otherwise.
  const bool own_legs = own != nullptr && !own->legs.empty();
  std::vector<LegOptions> legs = own_legs ? own->legs : sc.plan.legs;
  plan.laps = own != nullptr && own->laps ? *own->laps : sc.plan.laps;
  plan.reverse = own != nullptr && own->reverse
                     ? *own->reverse
                     : default_reverse && !own_legs && drive % 2 == 0 && TwoWay(sc, legs);
  if (plan.reverse) legs = ReverseLegs(sc, legs);
  const int m = static_cast<int>(legs.size());
  // round((k - 1) m / n) in integers: the default start, about (k - 1) / n of the lap on.
  const int rotation = own_legs ? 0 : (2 * (drive - 1) * m + drives) / (2 * drives) % m;
  const bool own_start = own != nullptr && own->start_leg;
  plan.start_leg = own_start ? *own->start_leg : rotation;
  if (!own_start && !own_legs && drive > 1 && WholeClosedRoad(sc, legs)) {
    // One leg round a closed road: start (k - 1) / n of the road on, and end there again.
    LegOptions& leg = legs.front();
    const double length = RoadGeometry(sc.roads[sc.FindRoad(leg.road)]).length();
    const double station = length * (drive - 1) / drives;
    leg.from_m = leg.reverse ? length - station : station;
    leg.to_m = leg.from_m;
    leg.text = LegPhrase(leg);
  }
  plan.legs.assign(legs.begin() + plan.start_leg, legs.end());
  plan.legs.insert(plan.legs.end(), legs.begin(), legs.begin() + plan.start_leg);
  return plan;
}

Scenario DriveScenario(const Scenario& sc, int drive, int drives,
                       const Eigen::Vector2d& drive1_start, DrivePlan* plan_out) {
  DrivePlan plan;
  if (drive == 1) {
    if (plan_out != nullptr) *plan_out = PlanOfDrive(sc, 1, drives);
    return sc;
  }
  Scenario s = sc;
  s.seed = DriveSeed(sc.seed, drive);
  s.terrain.seed = TerrainSeed(sc);
  s.frame_origin = sc.frame_origin.value_or(drive1_start);
  const auto take = [&s, &plan](const DrivePlan& p) {
    plan = p;
    s.plan.legs = p.legs;
    s.plan.laps = p.laps;
  };
  take(PlanOfDrive(sc, drive, drives));
  const DrivePlanOptions* own = OwnPlan(sc, drive);
  if (plan.reverse && !(own != nullptr && own->reverse) && !Drives(s)) {
    take(PlanOfDrive(sc, drive, drives, false));
    plan.reverse_dropped = true;
  }
  if (plan_out != nullptr) *plan_out = plan;
  return s;
}

}  // namespace wheelslam::simulation
