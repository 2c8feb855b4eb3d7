#include "backend/odometry_calibration.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wheelslam::backend {
namespace {

constexpr double kMinLogFactor = -7.0, kMaxLogFactor = 7.0;  // f in [1e-3, 1e3]
constexpr int kGridPoints = 281;
constexpr int kGoldenSteps = 60;

double NegativeLogLikelihood(const std::vector<HeadingInnovation>& innovations, double log_f) {
  const double f = std::exp(log_f);
  double sum = 0.0;
  for (const HeadingInnovation& i : innovations) {
    const double s = f * i.model_variance + i.measurement_variance;
    sum += std::log(s) + i.innovation_rad * i.innovation_rad / s;
  }
  return 0.5 * sum;
}

}  // namespace

int CountPassPairs(std::vector<HeadingInnovation> innovations) {
  std::sort(innovations.begin(), innovations.end(),
            [](const HeadingInnovation& x, const HeadingInnovation& y) {
              return x.new_row != y.new_row ? x.new_row < y.new_row
                                            : x.offset_rows < y.offset_rows;
            });
  struct Pair {
    int last_row;
    double offset;
  };
  std::vector<Pair> pairs;
  for (const HeadingInnovation& i : innovations) {
    const auto joins = [&i](const Pair& p) {
      return ContinuesPassPair(i.new_row, i.offset_rows, p.last_row, p.offset);
    };
    const auto it = std::find_if(pairs.begin(), pairs.end(), joins);
    if (it != pairs.end()) {
      it->last_row = i.new_row;
    } else {
      pairs.push_back({i.new_row, static_cast<double>(i.offset_rows)});
    }
  }
  return static_cast<int>(pairs.size());
}

VarianceFactor EstimateVarianceFactor(const std::vector<HeadingInnovation>& innovations) {
  VarianceFactor out;
  out.revisits = static_cast<int>(innovations.size());
  out.pass_pairs = CountPassPairs(innovations);
  if (innovations.empty()) {
    out.log_std = std::numeric_limits<double>::infinity();
    return out;
  }
  const auto nll = [&innovations](double log_f) {
    return NegativeLogLikelihood(innovations, log_f);
  };
  const double step = (kMaxLogFactor - kMinLogFactor) / (kGridPoints - 1);
  int best = 0;
  double best_value = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kGridPoints; ++k) {
    const double value = nll(kMinLogFactor + k * step);
    if (value < best_value) {
      best_value = value;
      best = k;
    }
  }
  double lo = kMinLogFactor + std::max(best - 1, 0) * step;
  double hi = kMinLogFactor + std::min(best + 1, kGridPoints - 1) * step;
  for (int k = 0; k < kGoldenSteps; ++k) {
    const double a = hi - 0.618 * (hi - lo), b = lo + 0.618 * (hi - lo);
    if (nll(a) < nll(b)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  const double log_f = 0.5 * (lo + hi);
  const double h = 1e-3;
  const double curvature =
      (nll(log_f + h) - 2.0 * nll(log_f) + nll(log_f - h)) / (h * h) * out.pass_pairs /
      static_cast<double>(innovations.size());
  out.factor = std::exp(log_f);
  out.log_std = curvature > 0.0 ? 1.0 / std::sqrt(curvature)
                                : std::numeric_limits<double>::infinity();
  out.at_search_bound = log_f <= kMinLogFactor + 0.01 || log_f >= kMaxLogFactor - 0.01;
  return out;
}

double OdometryScaleOf(const VarianceFactor& estimate) {
  if (estimate.pass_pairs < kMinCalibrationPassPairs || estimate.at_search_bound) return 1.0;
  // The configured model stays unless the revisits reject it (f = 1 beyond kCalibrationSigmas).
  if (std::log(estimate.factor) + kCalibrationSigmas * estimate.log_std >= 0.0) return 1.0;
  return std::clamp(estimate.factor, kMinHeadingVarianceFactor, 1.0);
}

}  // namespace wheelslam::backend
