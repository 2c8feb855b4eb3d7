#include "simulation/speed_profile.h"

#include <algorithm>
#include <cmath>

#include "common/random.h"

namespace wheelslam::simulation {
namespace {
enum Stream : uint64_t { kStops = 13 };
}  // namespace

double RouteTiming::TimeAt(const Route& route, double s) const {
  const std::vector<PathSample>& p = route.samples;
  auto it = std::upper_bound(p.begin(), p.end(), s,
                             [](double value, const PathSample& q) { return value < q.s; });
  if (it == p.begin()) return arrive_s.front();
  if (it == p.end()) return arrive_s.back();
  const size_t j = static_cast<size_t>(it - p.begin()) - 1;
  const double f = (s - p[j].s) / (p[j + 1].s - p[j].s);
  return depart_s[j] + f * (arrive_s[j + 1] - depart_s[j]);
}

RouteTiming TimeRoute(const Route& route, const VehicleOptions& vehicle, double start_time_s,
                      uint64_t seed) {
  const std::vector<PathSample>& p = route.samples;
  const size_t n = p.size();
  RouteTiming timing;
  std::vector<double> limit(n), dwell(n, 0.0);
  // Curvature from the heading over +-0.5 m, then the lateral-acceleration limit.
  size_t lo = 0, hi = 0;
  for (size_t j = 0; j < n; ++j) {
    while (p[j].s - p[lo].s > 0.5) ++lo;
    while (hi + 1 < n && p[hi + 1].s - p[j].s <= 0.5) ++hi;
    const double ds = p[hi].s - p[lo].s;
    const double kappa = ds > 0.0 ? std::abs(p[hi].heading - p[lo].heading) / ds : 0.0;
    limit[j] = std::min(p[j].cruise_mps,
                        std::sqrt(vehicle.max_lateral_accel_mps2 / std::max(kappa, 1e-9)));
  }
  // Occasional stops: exponential gaps along the route, none in the first or last 50 m.
  if (vehicle.stops_per_km > 0.0 && n > 2) {
    common::Rng rng(common::HashCombine(seed, kStops));
    const double rate = vehicle.stops_per_km / 1000.0;
    const double end = p.back().s - 50.0;
    double s = 50.0 - common::PortableLog(1.0 - rng.Uniform()) / rate;
    size_t j = 0;
    while (s < end) {
      while (j + 1 < n && p[j].s < s) ++j;
      limit[j] = 0.0;
      const double duration =
          vehicle.stop_min_s + (vehicle.stop_max_s - vehicle.stop_min_s) * rng.Uniform();
      dwell[j] += duration;
      timing.stopped_s += duration;
      ++timing.stops;
      s += 50.0 - common::PortableLog(1.0 - rng.Uniform()) / rate;
    }
  }
  std::vector<double> v(limit);
  v.front() = 0.0;
  v.back() = 0.0;
  for (size_t j = 1; j < n; ++j) {
    const double ds = p[j].s - p[j - 1].s;
    v[j] = std::min(v[j], std::sqrt(v[j - 1] * v[j - 1] + 2.0 * vehicle.max_accel_mps2 * ds));
  }
  for (size_t j = n - 1; j-- > 0;) {
    const double ds = p[j + 1].s - p[j].s;
    v[j] = std::min(v[j], std::sqrt(v[j + 1] * v[j + 1] + 2.0 * vehicle.max_decel_mps2 * ds));
  }
  timing.speed_mps = v;
  timing.arrive_s.resize(n);
  timing.depart_s.resize(n);
  timing.arrive_s[0] = start_time_s;
  timing.depart_s[0] = start_time_s + dwell[0];
  for (size_t j = 1; j < n; ++j) {
    const double ds = p[j].s - p[j - 1].s;
    timing.arrive_s[j] = timing.depart_s[j - 1] + 2.0 * ds / (v[j - 1] + v[j]);
    timing.depart_s[j] = timing.arrive_s[j] + dwell[j];
  }
  return timing;
}

}  // namespace wheelslam::simulation
