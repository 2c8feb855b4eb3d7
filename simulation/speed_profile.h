// Timing of the route: a speed profile under the cruise speed, the curvature limit
// v^2 |kappa| <= a_lat, acceleration and deceleration limits (forward and backward passes), and
// occasional stops, starting and ending at rest.
#pragma once

#include <cstdint>
#include <vector>

#include "simulation/route.h"
#include "simulation/scenario.h"

namespace wheelslam::simulation {

struct RouteTiming {
  std::vector<double> arrive_s;   ///< time the vehicle reaches each route sample [s]
  std::vector<double> depart_s;   ///< time it leaves it (later only at stops) [s]
  std::vector<double> speed_mps;  ///< speed at each sample [m/s]
  int stops = 0;
  double stopped_s = 0.0;
  /// Time at arc length s [s] (linear between samples; a stop's dwell lies at its sample).
  double TimeAt(const Route& route, double s) const;
};

RouteTiming TimeRoute(const Route& route, const VehicleOptions& vehicle, double start_time_s,
                      uint64_t seed);

}  // namespace wheelslam::simulation
