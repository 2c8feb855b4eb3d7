// Lap consistency of a trajectory that repeats a circuit (the metric of issue 2, for tests and
// benchmarks; evaluation/lap_consistency.py is the tool users run on output files): for every
// pose later than `warmup_s` after the start, the distance to the nearest pose that is more
// than `min_age_s` older and heads within `max_heading_difference_rad`; RMS, median, p95.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/angles.h"
#include "common/pose2.h"

namespace wheelslam::backend::testing {

struct LapConsistency {
  double rms = 0.0, median = 0.0, p95 = 0.0;
  int count = 0;
};

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * (v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - lo) * (v[hi] - v[lo]);
}

inline LapConsistency ComputeLapConsistency(
    const std::vector<double>& times, const std::vector<common::Pose2>& poses,
    double warmup_s = 160.0, double min_age_s = 60.0,
    double max_heading_difference_rad = common::DegToRad(30.0)) {
  std::vector<double> d;
  const double t0 = times.front();
  // |wrap(h_i - h_j)| <= gate  <=>  cos(h_i - h_j) >= cos(gate): a dot product of unit vectors.
  std::vector<double> c(poses.size()), s(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    c[i] = std::cos(poses[i].heading);
    s[i] = std::sin(poses[i].heading);
  }
  const double min_cos = std::cos(max_heading_difference_rad);
  for (size_t i = 0; i < poses.size(); ++i) {
    if (times[i] - t0 <= warmup_s) continue;
    double best = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < i && times[j] < times[i] - min_age_s; ++j) {
      if (c[i] * c[j] + s[i] * s[j] < min_cos) continue;
      const double dn = poses[i].north - poses[j].north, de = poses[i].east - poses[j].east;
      best = std::min(best, dn * dn + de * de);  // squared distance
    }
    if (std::isfinite(best)) d.push_back(std::sqrt(best));
  }
  LapConsistency out;
  out.count = static_cast<int>(d.size());
  double sum = 0.0;
  for (double x : d) sum += x * x;
  out.rms = d.empty() ? 0.0 : std::sqrt(sum / d.size());
  out.median = Percentile(d, 0.5);
  out.p95 = Percentile(d, 0.95);
  return out;
}

}  // namespace wheelslam::backend::testing
