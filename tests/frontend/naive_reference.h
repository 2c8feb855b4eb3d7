// A deliberately plain transliteration of shared/docs/frontend-reference.md, written separately
// from frontend/ (no copy-on-write, no caches, no threads, literal window shifting), for
// differential tests of the optimised filter on any parameters and data.
#pragma once

#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "common/dr_types.h"
#include "common/loop_closure.h"
#include "common/portable_math.h"
#include "common/pose2.h"
#include "frontend/frontend_options.h"
#include "frontend/particle_filter.h"

namespace wheelslam::frontend::testing {

struct NaiveResult {
  std::vector<LoopEvaluation> events;
  std::vector<common::Pose2> filter;
  std::vector<common::Pose2> best;
  std::vector<common::LoopClosure> best_closures;
  int resamplings = 0;
};

inline double Wrap(double a) {
  const double pi = 3.14159265358979323846;
  if (a > pi) return a - 2 * pi;
  if (a < -pi) return a + 2 * pi;
  return a;
}

inline int Key(double v, double g) {
  return v >= 0 ? static_cast<int>(std::ceil(v / g - 0.5))
                : -static_cast<int>(std::ceil(std::abs(v) / g - 0.5));
}

inline double Pearson(const std::vector<common::DrRow>& rows, int a, int b, int L) {
  double ma = 0, mb = 0;
  for (int j = 0; j < L; ++j) {
    ma += rows[a - L + 1 + j].roll;
    mb += rows[b - L + 1 + j].roll;
  }
  ma /= L;
  mb /= L;
  double sab = 0, saa = 0, sbb = 0;
  for (int j = 0; j < L; ++j) {
    const double x = rows[a - L + 1 + j].roll - ma, y = rows[b - L + 1 + j].roll - mb;
    sab += x * y;
    saa += x * x;
    sbb += y * y;
  }
  if (saa == 0 || sbb == 0) return std::nan("");
  return sab / std::sqrt(saa * sbb);
}

/// normals: 2 N per row from row 1 on; uniforms: N per resampling.
inline NaiveResult RunNaive(const std::vector<common::DrRow>& rows, int num_rows,
                            const FrontendOptions& o, const std::vector<double>& normals,
                            const std::vector<double>& uniforms) {
  struct Cell {
    double value, entry_heading, last_time;
    int count, first_row;
  };
  struct P {
    double n = 0, e = 0, h = 0, w = 0;
    std::map<std::pair<int, int>, Cell> map;
    std::vector<double> window;
    int fill = 0;
    std::pair<int, int> prev{0, 0};
    int last_revisit = -1000000;
    std::vector<common::Pose2> trajectory;
    std::vector<common::LoopClosure> closures;
  };
  const int N = o.particles, W = o.loop.window, L = o.loop.sequence_length;
  const double pi = 3.14159265358979323846;
  std::vector<P> ps(N);
  for (P& p : ps) {
    p.h = o.initial_heading;
    p.w = 1.0 / N;
    p.map[{0, 0}] = Cell{0.0, o.initial_heading, rows[0].time, 1, 0};
    p.window.assign(W, -1.0);
    p.trajectory.push_back({0, 0, p.h});
  }
  NaiveResult result;
  result.filter.push_back({0, 0, o.initial_heading});
  size_t next_normal = 0, next_uniform = 0;
  for (int i = 1; i < num_rows; ++i) {
    const common::DrRow& r = rows[i];
    for (int k = 0; k < N; ++k) {
      P& p = ps[k];
      const double z1 = normals[next_normal++], z2 = normals[next_normal++];
      const double phi = Wrap(p.h + r.heading_increment / 2);
      const double d = r.distance + o.motion.distance_std_ratio * r.distance * z1;
      const double dphi = r.heading_increment + o.motion.heading_increment_std * z2;
      double sin_phi, cos_phi;  // the same sin/cos as the filter: the logic is under test here
      common::PortableSinCos(phi, &sin_phi, &cos_phi);
      p.n += d * cos_phi;
      p.e += d * sin_phi;
      p.h = Wrap(p.h + dphi);
      const std::pair<int, int> c{Key(p.n, o.cell_size_m), Key(p.e, o.cell_size_m)};
      if (p.fill < W) {
        ++p.fill;
      } else {
        for (int s = 0; s + 1 < W; ++s) p.window[s] = p.window[s + 1];
        p.window[W - 1] = -1;
      }
      p.window[p.fill - 1] = -1;
      if (c == p.prev && p.last_revisit < i - 1) {
        Cell& cell = p.map[c];
        const double n = cell.count;
        cell.value = cell.value * n / (n + 1) + r.roll / (n + 1);
        cell.count += 1;
      } else if (p.map.count(c) == 0) {
        p.map[c] = Cell{r.roll, p.h, r.time, 1, i};
      } else if (r.time - p.map[c].last_time > o.loop.revisit_min_interval_s) {
        Cell& cell = p.map[c];
        if (!(std::abs(Wrap(p.h - cell.entry_heading)) > o.loop.max_heading_difference)) {
          cell.count += 1;
          const int kk = cell.first_row;
          if (kk >= L - 1) {
            p.last_revisit = i;
            const double corr = Pearson(rows, i, kk, L);
            p.window[p.fill - 1] = corr;
            int above = 0;
            double sq = 0;
            for (double v : p.window) {
              if (v > o.loop.correlation_threshold) {
                ++above;
                sq += v * v;
              }
            }
            const bool accepted =
                p.fill == W && above > o.loop.min_count_above && corr > o.loop.correlation_threshold;
            if (accepted) {
              const double rms = std::sqrt(sq / above);
              if (o.weight_update == WeightUpdate::kReference) {
                p.w *= std::exp(rms * above / W);
              } else {
                p.w *= (static_cast<double>(above) / W) * std::exp(rms);
              }
              cell.last_time = r.time;
              p.closures.push_back({i, kk, corr, above});
            }
            result.events.push_back({i, k, kk, corr, p.fill, above, accepted, p.w});
          }
        }
      }
      p.prev = c;
      p.trajectory.push_back({p.n, p.e, p.h});
    }
    double sum = 0;
    for (const P& p : ps) sum += p.w;
    double sq = 0;
    for (const P& p : ps) sq += (p.w / sum) * (p.w / sum);
    const double neff = 1.0 / sq;
    if (neff < o.resample_neff_ratio * N) {
      std::vector<double> cum(N);
      double c = 0;
      for (int k = 0; k < N; ++k) {
        c += ps[k].w / sum;
        cum[k] = c;
      }
      std::vector<P> next;
      for (int k = 0; k < N; ++k) {
        const double u = (k + uniforms[next_uniform++]) / N;
        int j = 0;
        while (j < N - 1 && !(cum[j] > u)) ++j;
        next.push_back(ps[j]);
        if (o.reset_weights_after_resampling) next.back().w = 1.0 / N;
      }
      ps = next;
      ++result.resamplings;
    } else {
      for (P& p : ps) p.w /= sum;
    }
    double mean_abs = 0;
    for (const P& p : ps) mean_abs += std::abs(p.h);
    mean_abs /= N;
    const bool shift = mean_abs > std::abs(mean_abs - pi);
    double total = 0;
    for (const P& p : ps) total += p.w;
    common::Pose2 m{0, 0, 0};
    for (const P& p : ps) {
      const double wn = p.w / total;
      m.north += wn * p.n;
      m.east += wn * p.e;
      m.heading += wn * ((shift && p.h < 0) ? p.h + 2 * pi : p.h);
    }
    m.heading = Wrap(m.heading);
    result.filter.push_back(m);
  }
  int best = 0;
  for (int k = 1; k < N; ++k) {
    if (ps[k].w > ps[best].w) best = k;
  }
  result.best = ps[best].trajectory;
  result.best_closures = ps[best].closures;
  return result;
}

}  // namespace wheelslam::frontend::testing
