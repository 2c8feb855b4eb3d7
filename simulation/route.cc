#include "simulation/route.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/angles.h"
#include "common/error.h"
#include "common/random.h"
#include "simulation/random_field.h"

namespace wheelslam::simulation {
namespace {

constexpr double kStep = 0.05;  // dense sampling along the path [m]

// Streams of the route's random draws (combined with the simulation seed).
enum Stream : uint64_t {
  kLaneOffset = 10,
  kWander = 11,
  kLaneChange = 12,
  kSpeed = 14,
  kLapOffset = 15
};

double SmoothStep(double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return 0.5 - 0.5 * std::cos(common::kPi * x);
}
double SmoothStepSlope(double x) {
  if (x <= 0.0 || x >= 1.0) return 0.0;
  return 0.5 * common::kPi * std::sin(common::kPi * x);
}

std::string Fmt(double v) {
  std::ostringstream out;
  out.precision(4);
  out << v;
  return out.str();
}

std::string LegName(const Scenario& sc, int leg) {
  return "plan.legs[" + std::to_string(leg) + "] ('" + sc.plan.legs[leg].text + "')";
}

// One leg as driven in one lap, with its lateral schedule.
struct LegInstance {
  int leg = 0, lap = 0, road = 0, direction = 1;
  double from = 0.0;    // station at tau = 0 (not wrapped)
  double travel = 0.0;  // distance along the road [m]
  double trim_start = 0.0, trim_end = 0.0;
  double lane_y = 0.0;  // lateral position of the starting lane's centre
  struct Change {
    double tau, dy;
  };
  std::vector<Change> changes;
  double offset = 0.0;   // this leg's offset within its lane
  double start_y = 0.0;  // lateral position at the leg's start, blended into lane_y + offset
  int end_lane = 0;
  double tau_global = 0.0;  // travel of all legs before this one
  double cruise = 0.0;
};

// Nominal stations of a leg: from, and travel along the road.
void LegStations(const Scenario& sc, const RoadGeometry& geo, int leg_index, double* from,
                 double* travel) {
  const LegOptions& leg = sc.plan.legs[leg_index];
  const double length = geo.length();
  double a = leg.from_m, b = leg.to_m;
  if (std::isnan(a)) a = leg.reverse ? length : 0.0;
  if (std::isnan(b)) b = leg.reverse ? 0.0 : length;
  for (double station : {a, b}) {
    if (station < -1e-9 || station > length + 1e-9) {
      throw common::ConfigError("key " + LegName(sc, leg_index) + ": station " + Fmt(station) +
                                " m is off road '" + leg.road + "' (length " + Fmt(length) + " m)");
    }
  }
  double d = leg.reverse ? a - b : b - a;
  if (geo.closed() && d <= 0.0) d += length;  // a closed road wraps round
  if (d < 1.0) {
    throw common::ConfigError(
        "key " + LegName(sc, leg_index) + ": drives " + Fmt(d) +
        " m, expected at least 1 m (forward legs need from < to, reverse legs "
        "from > to, except on closed roads)");
  }
  *from = a;
  *travel = d;
}

struct Pose {
  Eigen::Vector2d p;
  double heading;
};

Pose CentrePose(const RoadGeometry& geo, double station, int direction) {
  const CentreLinePoint c = geo.At(station);
  return {c.position, c.heading + (direction < 0 ? common::kPi : 0.0)};
}

}  // namespace

std::vector<int> LegalLanes(const RoadOptions& road, int direction) {
  std::vector<int> lanes;
  for (int lane = 0; lane < road.lanes; ++lane) {
    const double y = (lane - 0.5 * (road.lanes - 1)) * road.lane_width_m;
    const bool ok = road.one_way ? direction > 0 : (direction > 0 ? y >= -1e-9 : y <= 1e-9);
    if (ok) lanes.push_back(lane);
  }
  return lanes;
}

Route BuildRoute(const Scenario& sc, const std::vector<RoadGeometry>& roads, uint64_t seed) {
  const PlanOptions& plan = sc.plan;
  const int n = static_cast<int>(plan.legs.size());
  std::vector<double> leg_from(n), leg_travel(n);
  std::vector<int> leg_road(n), leg_dir(n);
  for (int k = 0; k < n; ++k) {
    leg_road[k] = sc.FindRoad(plan.legs[k].road);
    leg_dir[k] = plan.legs[k].reverse ? -1 : 1;
    LegStations(sc, roads[leg_road[k]], k, &leg_from[k], &leg_travel[k]);
    const std::vector<int> legal = LegalLanes(sc.roads[leg_road[k]], leg_dir[k]);
    const int lane = plan.legs[k].lane;
    if (legal.empty() ||
        (lane >= 0 && std::find(legal.begin(), legal.end(), lane) == legal.end())) {
      throw common::ConfigError(
          "key " + LegName(sc, k) + ": lane " + std::to_string(lane) + " of two-way road '" +
          plan.legs[k].road + "' is driven " + (leg_dir[k] > 0 ? "in reverse" : "forward") +
          " (lanes right of the centre line go forward, left of it in reverse)");
    }
  }

  // Junction turns: where a leg ends close to where the next starts but with another heading,
  // trim both so that the connector can turn with plan.junction_radius_m (like a corner fillet).
  // Where the next leg simply continues the previous one (laps of a closed road, straight on
  // through a junction), it starts from the previous leg's lane and lateral offset instead.
  std::vector<double> trim_end(n, 0.0), trim_start(n, 0.0);
  std::vector<bool> continues(n, false);  // leg k continues leg k-1 (cyclically)
  for (int k = 0; k < n; ++k) {
    const int next = (k + 1) % n;
    const RoadGeometry& ga = roads[leg_road[k]];
    const RoadGeometry& gb = roads[leg_road[next]];
    const Pose a = CentrePose(ga, leg_from[k] + leg_dir[k] * leg_travel[k], leg_dir[k]);
    const Pose b = CentrePose(gb, leg_from[next], leg_dir[next]);
    const double turn = std::abs(common::WrapAngle(b.heading - a.heading));
    const double tangent = plan.junction_radius_m * std::tan(0.5 * turn);
    const double gap = (b.p - a.p).norm();
    if (turn > common::DegToRad(0.01) && turn < common::DegToRad(150.0) && gap < tangent) {
      const double trim = std::min({tangent, 0.4 * leg_travel[k], 0.4 * leg_travel[next]});
      trim_end[k] = trim;
      trim_start[next] = trim;
    }
    // Nearly straight on: the next leg takes over the lateral position (a lane change or an
    // offset would otherwise have to happen within the few centimetres of the connector).
    if (turn < common::DegToRad(30.0) && gap < std::max(1.0, tangent)) continues[next] = true;
  }

  // Expand the laps and draw each leg's lateral schedule.
  common::Rng offset_rng(common::HashCombine(seed, kLaneOffset));
  common::Rng change_rng(common::HashCombine(seed, kLaneChange));
  common::Rng wander_rng(common::HashCombine(seed, kWander));
  common::Rng speed_rng(common::HashCombine(seed, kSpeed));
  common::Rng lap_offset_rng(common::HashCombine(seed, kLapOffset));
  const RandomField1d wander_field(&wander_rng, Correlation::kGaussian, plan.lane_wander_std_m,
                                   plan.lane_wander_correlation_m, 1.0, 24);
  const RandomField1d speed_field(&speed_rng, Correlation::kGaussian, sc.vehicle.speed_variation,
                                  sc.vehicle.speed_variation_correlation_m, 1.0, 24);
  const double lc = plan.lane_change_length_m;
  Route route;
  std::vector<LegInstance> legs;
  double tau_global = 0.0;
  double previous_offset = std::numeric_limits<double>::quiet_NaN();
  for (int lap = 0; lap < plan.laps; ++lap) {
    // This lap's line: one offset for all its legs, so two laps differ by up to lap_offset_m.
    const double lap_offset =
        plan.lap_offset_m > 0.0 ? plan.lap_offset_m * (lap_offset_rng.Uniform() - 0.5) : 0.0;
    for (int k = 0; k < n; ++k) {
      LegInstance li;
      li.leg = k;
      li.lap = lap;
      li.road = leg_road[k];
      li.direction = leg_dir[k];
      li.from = leg_from[k];
      li.travel = leg_travel[k];
      li.trim_start = (lap == 0 && k == 0) ? 0.0 : trim_start[k];
      li.trim_end = (lap == plan.laps - 1 && k == n - 1) ? 0.0 : trim_end[k];
      const RoadOptions& road = sc.roads[li.road];
      const RoadGeometry& geo = roads[li.road];
      const std::vector<int> legal = LegalLanes(road, li.direction);
      const LegInstance* prev = legs.empty() ? nullptr : &legs.back();
      const bool continuation = prev != nullptr && continues[k];
      int lane = plan.legs[k].lane >= 0 ? plan.legs[k].lane
                                        : (li.direction > 0 ? legal.back() : legal.front());
      if (continuation && plan.legs[k].lane < 0 && prev->road == li.road &&
          prev->direction == li.direction) {
        lane = prev->end_lane;  // keep the lane round a closed road
      }
      li.lane_y = geo.LaneCentre(lane);
      if (legal.size() >= 2 && plan.lane_changes_per_km > 0.0) {
        const double rate = plan.lane_changes_per_km / 1000.0;
        double tau = li.trim_start + lc - common::PortableLog(1.0 - change_rng.Uniform()) / rate;
        while (tau < li.travel - li.trim_end - lc) {
          const auto it = std::find(legal.begin(), legal.end(), lane);
          const int pos = static_cast<int>(it - legal.begin());
          int next_pos = pos == 0 ? 1
                                  : (pos + 1 == static_cast<int>(legal.size())
                                         ? pos - 1
                                         : (change_rng.Uniform() < 0.5 ? pos - 1 : pos + 1));
          const int next_lane = legal[next_pos];
          li.changes.push_back({tau, geo.LaneCentre(next_lane) - geo.LaneCentre(lane)});
          lane = next_lane;
          ++route.lane_changes;
          tau += 2.0 * lc - common::PortableLog(1.0 - change_rng.Uniform()) / rate;
        }
      }
      li.end_lane = lane;
      li.offset = plan.lane_offset_std_m * offset_rng.Normal() + lap_offset;
      if (continuation) {
        // Start where the previous leg ended (lateral positions to the right of travel).
        const double prev_end = prev->lane_y + prev->offset;
        double prev_end_y = prev_end;
        for (const LegInstance::Change& c : prev->changes) prev_end_y += c.dy;
        li.start_y = li.direction * prev->direction * prev_end_y;
      } else {
        li.start_y = li.lane_y + (std::isnan(previous_offset) ? li.offset : previous_offset);
      }
      previous_offset = li.offset;
      li.tau_global = tau_global;
      tau_global += li.travel;
      li.cruise =
          std::isnan(plan.legs[k].speed_mps) ? sc.vehicle.speed_mps : plan.legs[k].speed_mps;
      legs.push_back(std::move(li));
    }
  }

  // The wander and the speed variation are smooth (Gaussian correlation over ~100 m): tabulate
  // them every 0.5 m of travel and interpolate, instead of summing modes at every 5 cm sample.
  constexpr double kTable = 0.5;
  const int table_size = static_cast<int>(std::ceil(tau_global / kTable)) + 2;
  std::vector<double> wander_value(table_size), wander_slope(table_size), speed_factor(table_size);
  for (int i = 0; i < table_size; ++i) {
    wander_value[i] = wander_field.Value(i * kTable);
    wander_slope[i] = wander_field.Derivative(i * kTable);
    speed_factor[i] = std::clamp(1.0 + speed_field.Value(i * kTable), 0.5, 1.5);
  }
  auto table = [&](const std::vector<double>& t, double x) {
    const double f = std::clamp(x / kTable, 0.0, static_cast<double>(table_size - 1) - 1e-9);
    const int i = static_cast<int>(f);
    return t[i] + (f - i) * (t[i + 1] - t[i]);
  };
  route.samples.reserve(static_cast<size_t>(1.2 * tau_global / kStep) + 1000);
  const double max_curvature = 1.0 / sc.vehicle.min_turn_radius_m;
  auto push = [&route](PathSample sample) {
    if (route.samples.empty()) {
      sample.s = 0.0;
      route.samples.push_back(sample);
      return;
    }
    const PathSample& last = route.samples.back();
    const double step = (sample.position - last.position).norm();
    if (step < 1e-9) return;
    sample.heading = last.heading + common::WrapAngle(sample.heading - last.heading);
    sample.s = last.s + step;
    route.samples.push_back(sample);
  };
  auto cruise_at = [&](const LegInstance& li, double tau) {
    return li.cruise * table(speed_factor, li.tau_global + tau);
  };

  for (size_t i = 0; i < legs.size(); ++i) {
    const LegInstance& li = legs[i];
    const RoadGeometry& geo = roads[li.road];
    const int d = li.direction;
    auto lateral = [&](double tau, double* slope) {
      // From start_y to lane_y + offset over the first lane_change_length_m, then lane changes.
      const double jump = li.start_y - (li.lane_y + li.offset);
      const double x = (tau - li.trim_start) / lc;
      double y = li.lane_y + li.offset + jump * (1.0 - SmoothStep(x));
      double dy = -jump * SmoothStepSlope(x) / lc;
      for (const LegInstance::Change& c : li.changes) {
        y += c.dy * SmoothStep((tau - c.tau) / lc);
        dy += c.dy * SmoothStepSlope((tau - c.tau) / lc) / lc;
      }
      y += table(wander_value, li.tau_global + tau);
      dy += table(wander_slope, li.tau_global + tau);
      *slope = dy;
      return y;
    };
    auto leg_sample = [&](double tau) {
      const double u = li.from + d * tau;
      const CentreLinePoint c = geo.At(u);
      double dy_dtau;
      const double y = lateral(tau, &dy_dtau);
      const double along = 1.0 - c.curvature * y;  // d(position)/du along the centre line
      if (along < 0.05) {
        throw common::ConfigError("key network.roads." + sc.roads[li.road].name +
                                  ".corner_radius_m: a curve is too tight for the lateral offset " +
                                  Fmt(y) + " m of " + LegName(sc, li.leg));
      }
      PathSample s;
      s.position = c.position + y * Right(c.heading);
      s.heading = c.heading + std::atan2(d * dy_dtau, along) + (d < 0 ? common::kPi : 0.0);
      s.station = geo.WrapStation(u);
      s.lateral = y;
      s.cruise_mps = cruise_at(li, tau);
      return s;
    };

    const double tau0 = li.trim_start, tau1 = li.travel - li.trim_end;
    const PathSample first = leg_sample(tau0);

    // Connector from the previous leg's end to this leg's start.
    if (!route.samples.empty()) {
      const PathSample a = route.samples.back();
      const RoutePiece& prev_piece = route.pieces.back();
      const Eigen::Vector2d pa = a.position, pb = first.position;
      const double chord = (pb - pa).norm();
      const double turn = common::WrapAngle(first.heading - a.heading);
      if (chord > 1e-6 || std::abs(turn) > 1e-6) {
        const std::string between = LegName(sc, legs[i - 1].leg) + " to " + LegName(sc, li.leg);
        if (chord > plan.max_connector_m) {
          throw common::ConfigError("key plan.legs: " + between + ": the legs are " + Fmt(chord) +
                                    " m apart, more than plan.max_connector_m = " +
                                    Fmt(plan.max_connector_m) + " m; the plan must connect");
        }
        const double c4 = std::cos(0.25 * turn);
        const double handle = chord / (3.0 * c4 * c4);
        const Eigen::Vector2d p0 = pa, p1 = pa + handle * Forward(a.heading),
                              p2 = pb - handle * Forward(first.heading), p3 = pb;
        auto point = [&](double t) {
          const double u = 1.0 - t;
          return Eigen::Vector2d(u * u * u * p0 + 3 * u * u * t * p1 + 3 * u * t * t * p2 +
                                 t * t * t * p3);
        };
        auto d1 = [&](double t) {
          const double u = 1.0 - t;
          return Eigen::Vector2d(3 * u * u * (p1 - p0) + 6 * u * t * (p2 - p1) +
                                 3 * t * t * (p3 - p2));
        };
        auto d2 = [&](double t) {
          return Eigen::Vector2d(6 * (1 - t) * (p2 - 2 * p1 + p0) + 6 * t * (p3 - 2 * p2 + p1));
        };
        double length = 0.0;
        for (int j = 1; j <= 64; ++j) length += (point(j / 64.0) - point((j - 1) / 64.0)).norm();
        const int steps = std::max(2, static_cast<int>(std::ceil(2.0 * length / kStep)));
        double worst = 0.0;
        for (int j = 0; j <= steps; ++j) {
          const double t = static_cast<double>(j) / steps;
          const Eigen::Vector2d v = d1(t), w = d2(t);
          const double speed = v.norm();
          const double kappa =
              speed < 1e-12 ? 1e12
                            : std::abs(v.x() * w.y() - v.y() * w.x()) / (speed * speed * speed);
          worst = std::max(worst, kappa);
        }
        if (worst > max_curvature * (1.0 + 1e-9)) {
          throw common::ConfigError(
              "key plan.legs: " + between + ": the connecting turn (" + Fmt(chord) + " m, " +
              Fmt(std::abs(common::RadToDeg(turn))) + " deg) has radius " + Fmt(1.0 / worst) +
              " m, tighter than vehicle.min_turn_radius_m = " + Fmt(sc.vehicle.min_turn_radius_m) +
              " m (U-turns need lanes further apart; junction turns a larger "
              "plan.junction_radius_m; a leg must start ahead of where the previous one ends)");
        }
        RoutePiece piece;
        piece.connector = true;
        piece.leg = legs[i - 1].leg;
        piece.lap = legs[i - 1].lap;
        piece.from = {prev_piece.road, a.station, a.lateral, prev_piece.direction};
        piece.to = {li.road, first.station, first.lateral, li.direction};
        route.pieces.push_back(piece);
        const double cruise = std::min(a.cruise_mps, first.cruise_mps);
        for (int j = 1; j < steps; ++j) {
          const double t = static_cast<double>(j) / steps;
          PathSample s;
          s.position = point(t);
          const Eigen::Vector2d v = d1(t);
          s.heading = std::atan2(v.y(), v.x());
          s.piece = static_cast<int>(route.pieces.size()) - 1;
          s.station = t;
          s.cruise_mps = cruise;
          push(s);
        }
      }
    }

    RoutePiece piece;
    piece.leg = li.leg;
    piece.lap = li.lap;
    piece.road = li.road;
    piece.direction = d;
    route.pieces.push_back(piece);
    const int steps = std::max(1, static_cast<int>(std::ceil((tau1 - tau0) / kStep)));
    for (int j = 0; j <= steps; ++j) {
      PathSample s = j == 0 ? first : leg_sample(tau0 + (tau1 - tau0) * j / steps);
      s.piece = static_cast<int>(route.pieces.size()) - 1;
      push(s);
    }
  }
  return route;
}

}  // namespace wheelslam::simulation
