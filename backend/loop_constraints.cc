#include "backend/loop_constraints.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace wheelslam::backend {

double RollCorrelation(const std::vector<common::DrRow>& rows, int a, int b, int length) {
  const int a0 = a - length + 1, b0 = b - length + 1;
  if (a0 < 0 || b0 < 0 || a >= static_cast<int>(rows.size()) ||
      b >= static_cast<int>(rows.size())) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double ma = 0.0, mb = 0.0;
  for (int j = 0; j < length; ++j) {
    ma += rows[a0 + j].roll;
    mb += rows[b0 + j].roll;
  }
  ma /= length;
  mb /= length;
  double saa = 0.0, sbb = 0.0, sab = 0.0;
  for (int j = 0; j < length; ++j) {
    const double da = rows[a0 + j].roll - ma, db = rows[b0 + j].roll - mb;
    saa += da * da;
    sbb += db * db;
    sab += da * db;
  }
  // A flat profile (std below 1e-10 rad, rounding of a constant) has no correlation.
  constexpr double kMinVariance = 1e-20;
  if (!(saa > kMinVariance * length) || !(sbb > kMinVariance * length)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return sab / std::sqrt(saa * sbb);
}

RefinedClosure RefineClosure(const common::LoopClosure& closure,
                             const std::vector<common::DrRow>& rows,
                             const ConstraintModelOptions& options) {
  const int length = options.sequence_length;
  RefinedClosure out;
  out.closure = closure;
  out.matched_row = closure.matched_row;
  out.correlation = RollCorrelation(rows, closure.row, closure.matched_row, length);
  if (options.max_lag_rows == 0) return out;
  const int lo = std::max(closure.matched_row - options.max_lag_rows, length - 1);
  const int hi = std::min(closure.matched_row + options.max_lag_rows, closure.row - 1);
  int best = -1;
  double best_r = -std::numeric_limits<double>::infinity();
  for (int k = lo; k <= hi; ++k) {
    const double r = RollCorrelation(rows, closure.row, k, length);
    if (std::isfinite(r) && r > best_r) {
      best_r = r;
      best = k;
    }
  }
  if (best < 0) return out;  // no defined correlation nearby: keep the closure as it came
  out.matched_row = best;
  out.correlation = best_r;
  if (options.subsample && best > lo && best < hi) {
    const double rm = RollCorrelation(rows, closure.row, best - 1, length);
    const double rp = RollCorrelation(rows, closure.row, best + 1, length);
    const double curvature = rm - 2.0 * best_r + rp;
    if (std::isfinite(rm) && std::isfinite(rp) && curvature < 0.0) {
      out.fraction = std::clamp(0.5 * (rm - rp) / curvature, -0.5, 0.5);
    }
  }
  return out;
}

std::vector<common::RelativePoseConstraint> ClosureConstraints(
    const RefinedClosure& refined, const std::vector<common::DrRow>& rows,
    const ConstraintModelOptions& options) {
  const double f = refined.fraction;
  const int k = refined.matched_row;
  // Row i sits f rows past row k': f times the length of the step after (f > 0) or before k'.
  double step = 0.0;
  if (f > 0.0 && k + 1 < static_cast<int>(rows.size())) step = rows[k + 1].distance;
  if (f < 0.0) step = rows[k].distance;
  const double inflation = options.split_information ? options.pairs : 1.0;
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  information(0, 0) = 1.0 / (options.along_track_std_m * options.along_track_std_m);
  information(1, 1) = 1.0 / (options.cross_track_std_m * options.cross_track_std_m);
  information(2, 2) = 1.0 / (options.heading_std_rad * options.heading_std_rad);
  information /= inflation;

  std::vector<common::RelativePoseConstraint> out;
  for (int p = 0; p < options.pairs; ++p) {
    const int m = p * options.pair_spacing_rows;
    const int from = k - m, to = refined.closure.row - m;
    if (from < 0 || from >= to) break;
    common::RelativePoseConstraint c;
    c.from = from;
    c.to = to;
    c.measurement = {f * step, 0.0, 0.0};
    c.information = information;
    c.is_loop = true;
    out.push_back(c);
  }
  return out;
}

}  // namespace wheelslam::backend
