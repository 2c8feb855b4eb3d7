// A synthetic world for Smoother tests: a stadium-shaped circuit (two 100 m straights, two
// 15 m-radius half circles) driven several laps with a DR row every 0.5 m, a dead reckoning
// that drifts (gyro bias and noise on the heading increments, scale noise on the distance), and
// loop closures where the true trajectory revisits a place, as the front-end would report them.
#pragma once

#include <cmath>
#include <vector>

#include "common/angles.h"
#include "common/dr_types.h"
#include "common/loop_closure.h"
#include "common/pose2.h"
#include "common/random.h"

namespace wheelslam::backend::testing {

struct SyntheticCircuit {
  std::vector<common::DrRow> rows;
  std::vector<common::Pose2> truth;
  std::vector<common::LoopClosure> closures;  // ordered by row
  int rows_per_lap = 0;
  double initial_heading = 0.3;
  double lap_length_m = 0.0;

  SyntheticCircuit(int laps, uint64_t seed, double gyro_bias_rad_per_row = 2e-4) {
    common::Rng rng(seed);
    const double step = 0.5, straight = 100.0, radius = 15.0;
    const double lap_length = 2 * straight + 2 * common::kPi * radius;
    rows_per_lap = static_cast<int>(std::round(lap_length / step));
    const int n = laps * rows_per_lap + 1;
    // True heading increment per row along the circuit's arc length.
    const auto curvature = [&](double s) {
      s = std::fmod(s, lap_length);
      if (s < straight) return 0.0;
      if (s < straight + common::kPi * radius) return 1.0 / radius;
      if (s < 2 * straight + common::kPi * radius) return 0.0;
      return 1.0 / radius;
    };
    common::Pose2 p{0.0, 0.0, initial_heading};
    truth.push_back(p);
    rows.push_back({0.0, 0.0, initial_heading, 0.0});
    for (int i = 1; i < n; ++i) {
      const double s = (i - 0.5) * step;
      const double dphi = curvature(s) * step;
      // Exact motion along the arc (the reference DR's midpoint rule is exact for circles).
      const double phi = p.heading + 0.5 * dphi;
      const double chord = dphi == 0.0 ? step : 2.0 * std::sin(0.5 * dphi) / curvature(s);
      p = {p.north + chord * std::cos(phi), p.east + chord * std::sin(phi),
           common::WrapAngle(p.heading + dphi)};
      truth.push_back(p);
      common::DrRow r;
      r.time = 0.1 * i;
      r.distance = chord * (1.0 + 0.002 * rng.Normal());
      r.heading_increment = dphi + gyro_bias_rad_per_row + 2e-4 * rng.Normal();
      // The road's bank angle as a function of the place on the circuit, plus sensor noise.
      const double u = std::fmod(i * step, lap_length) / lap_length * common::kTwoPi;
      r.roll = 0.01 * std::sin(3 * u) + 0.006 * std::sin(11 * u + 1.0) +
               0.003 * std::sin(29 * u + 2.0) + 0.0005 * rng.Normal();
      rows.push_back(r);
    }
    // A closure every 10 rows from the second lap on: the row of the first lap at the same
    // place (the front-end matches the cell's first visit), as long as 100 rows precede it.
    for (int i = rows_per_lap + 100; i < n; i += 10) {
      const int k = static_cast<int>(std::round(std::fmod(i * step, lap_length) / step));
      if (k >= 99 && k < i) closures.push_back({i, k, 0.8, 4});
    }
    lap_length_m = lap_length;
  }
};

}  // namespace wheelslam::backend::testing
