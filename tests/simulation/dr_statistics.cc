#include "dr_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "common/angles.h"

namespace wheelslam::simulation::testing {
namespace {

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const double pos = p / 100.0 * (v.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (pos - i) * (v[i + 1] - v[i]);
}

}  // namespace

RollStatistics ComputeRollStatistics(const std::vector<common::DrRow>& rows) {
  const size_t n = rows.size();
  double mean = 0.0;
  for (const common::DrRow& r : rows) mean += r.roll;
  mean /= n;
  std::vector<double> x(n);
  for (size_t i = 0; i < n; ++i) x[i] = rows[i].roll - mean;
  double step = 0.0;
  for (size_t i = 1; i < n; ++i) step += rows[i].distance;
  step /= (n - 1);
  const int max_lag = static_cast<int>(std::min<size_t>(n / 2, static_cast<size_t>(300.0 / step)));
  std::vector<double> acf(max_lag);
  for (int k = 0; k < max_lag; ++k) {
    double c = 0.0;
    for (size_t i = 0; i + k < n; ++i) c += x[i] * x[i + k];
    acf[k] = c / (n - k);
  }
  const double variance = acf[0];
  for (double& a : acf) a /= variance;
  auto lag = [&](double level) {
    for (int k = 1; k < max_lag; ++k) {
      if (acf[k] < level) return step * (k - 1 + (acf[k - 1] - level) / (acf[k - 1] - acf[k]));
    }
    return std::nan("");
  };
  RollStatistics s;
  s.mean_deg = common::RadToDeg(mean);
  s.std_deg = common::RadToDeg(std::sqrt(variance));
  s.lag_09_m = lag(0.9);
  s.lag_05_m = lag(0.5);
  s.lag_1e_m = lag(std::exp(-1.0));
  return s;
}

DeadReckoning Integrate(const std::vector<common::DrRow>& rows) {
  DeadReckoning dr;
  double h = rows[0].heading_increment, n = 0.0, e = 0.0;
  dr.north.push_back(0.0);
  dr.east.push_back(0.0);
  dr.heading.push_back(h);
  for (size_t i = 1; i < rows.size(); ++i) {
    const double phi = h + rows[i].heading_increment / 2.0;  // unwrapped: same cos/sin as wrapped
    n += rows[i].distance * std::cos(phi);
    e += rows[i].distance * std::sin(phi);
    h += rows[i].heading_increment;
    dr.north.push_back(n);
    dr.east.push_back(e);
    dr.heading.push_back(h);
  }
  return dr;
}

RevisitStatistics ComputeRevisitStatistics(const SimulationResult& result) {
  const std::vector<TruthRow>& t = result.truth;
  const size_t n = t.size();
  constexpr double kRadius = 1.5;
  auto key = [](double north, double east) {
    const int64_t a = static_cast<int64_t>(std::floor(north / kRadius));
    const int64_t b = static_cast<int64_t>(std::floor(east / kRadius));
    return static_cast<int64_t>((static_cast<uint64_t>(a) << 32) ^ (static_cast<uint64_t>(b) & 0xffffffffu));
  };
  std::unordered_map<int64_t, std::vector<int>> grid;
  for (size_t i = 0; i < n; ++i) grid[key(t[i].north, t[i].east)].push_back(static_cast<int>(i));
  std::vector<double> s(n, 0.0), true_heading(n, t[0].heading);
  for (size_t i = 1; i < n; ++i) {
    s[i] = s[i - 1] + t[i].distance;
    true_heading[i] = true_heading[i - 1] + common::WrapAngle(t[i].heading - t[i - 1].heading);
  }
  const DeadReckoning dr = Integrate(result.dr);
  std::vector<double> diff, ratio, drift;
  for (size_t j = 0; j < n; ++j) {
    std::vector<std::pair<int, double>> near;
    const int64_t a = static_cast<int64_t>(std::floor(t[j].north / kRadius));
    const int64_t b = static_cast<int64_t>(std::floor(t[j].east / kRadius));
    for (int64_t da = -1; da <= 1; ++da) {
      for (int64_t db = -1; db <= 1; ++db) {
        auto it = grid.find(static_cast<int64_t>((static_cast<uint64_t>(a + da) << 32) ^
                                                 (static_cast<uint64_t>(b + db) & 0xffffffffu)));
        if (it == grid.end()) continue;
        for (int i : it->second) {
          const double d = std::hypot(t[i].north - t[j].north, t[i].east - t[j].east);
          if (d > kRadius || t[j].time - t[i].time <= 60.0) continue;
          if (std::abs(common::WrapAngle(t[i].heading - t[j].heading)) >= common::DegToRad(30.0))
            continue;
          near.push_back({i, d});
        }
      }
    }
    if (near.empty()) continue;
    int latest = 0;
    for (const auto& c : near) latest = std::max(latest, c.first);
    int best = -1;
    double best_d = 1e9;
    for (const auto& c : near) {
      if (c.first >= latest - 40 && c.second < best_d) {
        best = c.first;
        best_d = c.second;
      }
    }
    const size_t i = static_cast<size_t>(best);
    diff.push_back(common::RadToDeg(result.dr[j].roll - result.dr[i].roll));
    const double travelled = s[j] - s[i];
    const double en = (dr.north[j] - dr.north[i]) - (t[j].north - t[i].north);
    const double ee = (dr.east[j] - dr.east[i]) - (t[j].east - t[i].east);
    ratio.push_back(100.0 * std::hypot(en, ee) / travelled);
    const double dh = (dr.heading[j] - dr.heading[i]) - (true_heading[j] - true_heading[i]);
    drift.push_back(common::RadToDeg(dh) / travelled * 100.0);
  }
  RevisitStatistics r;
  r.pairs = static_cast<int>(diff.size());
  if (r.pairs < 10) return r;
  double m = 0.0, v = 0.0;
  for (double d : diff) m += d;
  m /= diff.size();
  for (double d : diff) v += (d - m) * (d - m);
  r.lap_diff_std_deg = std::sqrt(v / diff.size());
  r.error_median_pct = Percentile(ratio, 50.0);
  r.error_p95_pct = Percentile(ratio, 95.0);
  r.heading_drift_deg_per_100m = Percentile(drift, 50.0);
  return r;
}

}  // namespace wheelslam::simulation::testing
