// Synthetic DR data for the front-end tests: laps of a rounded-rectangle circuit with a roll
// profile tied to the position along the lap (plus noise), so revisits correlate.
#pragma once

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "common/dr_io.h"
#include "common/dr_types.h"
#include "common/random.h"

namespace wheelslam::frontend::testing {

inline std::vector<common::DrRow> MakeCircuitRows(uint64_t seed, int laps, double lap_m = 240.0) {
  common::Rng rng(seed);
  std::vector<common::DrRow> rows;
  const double step = 0.5;
  const int per_lap = static_cast<int>(lap_m / step);
  // Heading-rate profile: four straights and four 90-degree turns per lap.
  std::vector<double> curvature(per_lap, 0.0);
  const int turn = per_lap / 16;
  for (int q = 0; q < 4; ++q) {
    for (int j = 0; j < turn; ++j) curvature[q * per_lap / 4 + j] = (M_PI / 2) / turn;
  }
  std::vector<double> bank(per_lap);
  double phase1 = rng.Uniform() * 6.28, phase2 = rng.Uniform() * 6.28;
  for (int j = 0; j < per_lap; ++j) {
    const double s = j * step;
    bank[j] = -0.028 + 0.008 * std::sin(s / 9.0 + phase1) + 0.005 * std::sin(s / 3.7 + phase2);
  }
  double t = 1000.0;
  rows.push_back({t, 0.0, 0.3, bank[0]});
  const double drift = 0.00004 * (rng.Uniform() - 0.5);
  for (int lap = 0; lap < laps; ++lap) {
    for (int j = (lap == 0 ? 1 : 0); j < per_lap; ++j) {
      t += 0.08 + 0.01 * rng.Uniform();
      rows.push_back({t, step, curvature[j] + drift + 0.0003 * rng.Normal(),
                      bank[j] + 0.0005 * rng.Normal()});
    }
  }
  return rows;
}

inline std::vector<double> Draws(uint64_t seed, size_t n, bool uniform) {
  common::Rng rng(seed);
  std::vector<double> v(n);
  for (double& x : v) x = uniform ? rng.Uniform() : rng.Normal();
  return v;
}

/// Real data when present (tests skip otherwise).
inline std::string SharedData(const std::string& relative) {
  return std::string(WHEELSLAM_SHARED_DATA) + "/" + relative;
}
inline bool Exists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace wheelslam::frontend::testing
