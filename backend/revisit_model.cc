#include "backend/revisit_model.h"

#include "backend/loop_constraints.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace wheelslam::backend {
namespace {

// Noise floors of the two residuals (a noise-free simulation must not take log 0).
constexpr double kRollFloorRad = 1e-5;
constexpr double kCurvatureFloorRad = 1e-7;
// The residual at the best offset must be below this fraction of the median residual over the
// search for the offset to count as located (noise alone gives 0.8-1).
constexpr double kMaxResidualRatio = 0.5;
// The curvature profile enters the offset's likelihood only if the new pass's DR heading over
// the profile departs from a straight line by more than this RMS (a bend; a straight road with
// Wheel-INS noise and drift: a few hundredths of a degree).
constexpr double kMinBendRad = 0.5 * 3.14159265358979323846 / 180.0;
// The curvature enters only where its variation over the profile is this many times the white
// read-out noise left on the smoothed heading increments: a read-out error of 1 deg on 5-row
// means is 0.28 deg/row, as large as a 130 m bend's curvature, and its matches between passes
// located revisits metres off with sub-metre stds (Wheel-INS's own rows: about 0.02 deg/row).
constexpr double kMinCurvatureSnr = 2.0;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Median of i - k over a span's closures: the particle's offset.
double MedianOffset(const std::vector<common::LoopClosure>& closures, const RevisitSpan& span) {
  std::vector<double> offsets;
  offsets.reserve(span.members.size());
  for (int j : span.members) offsets.push_back(closures[j].row - closures[j].matched_row);
  return Median(offsets);
}

// Half-width of the offset search about an offset of d0 rows: +-lag_fraction x d0, clamped to
// [min_lag_rows, max_lag_rows].
double SearchHalfWidthRows(const RevisitModelOptions& options, double d0) {
  return std::clamp(options.lag_fraction * d0, double(options.min_lag_rows),
                    double(std::max(options.min_lag_rows, options.max_lag_rows)));
}

// Integrated autocorrelation time (rows per independent sample) of a residual series: 1 + 2 sum
// of its autocorrelation up to the first lag where it falls below 0.05 (Sokal's window).
double AutocorrelationTime(const std::vector<double>& e) {
  const int n = static_cast<int>(e.size());
  if (n < 8) return 1.0;
  double mean = 0.0;
  for (double v : e) mean += v;
  mean /= n;
  double c0 = 0.0;
  for (double v : e) c0 += (v - mean) * (v - mean);
  if (!(c0 > 0.0)) return 1.0;
  double tau = 1.0;
  for (int lag = 1; lag < n / 4; ++lag) {
    double c = 0.0;
    for (int j = lag; j < n; ++j) c += (e[j] - mean) * (e[j - lag] - mean);
    const double rho = c / c0;
    if (rho < 0.05) break;
    tau += 2.0 * rho;
  }
  return std::min(tau, n / 4.0);
}

// Variance of white noise on the recorded heading (a read-out error that does not accumulate)
// over rows [r0, r1], from the second differences of the heading: w_j - 2 w_(j-1) + w_(j-2) has
// 6 sigma^2, while a road's curvature changes by far less per row; the median (1.4826 MAD about 0)
// ignores the turns. Wheel-INS's own rows give about (0.04 deg)^2 (the wheel-rotation jitter).
double HeadingReadoutVariance(const std::vector<common::DrRow>& rows, int r0, int r1) {
  std::vector<double> second;
  for (int j = std::max(r0, 2); j <= r1; ++j) {
    second.push_back(std::abs(rows[j].heading_increment - rows[j - 1].heading_increment));
  }
  if (second.size() < 8) return 0.0;
  const double sigma = 1.4826 * Median(second);
  return sigma * sigma / 6.0;
}

// The two passes' profiles compared at offset D over rows [j0, j1] of the new pass.
struct Profiles {
  const std::vector<common::DrRow>* rows;
  std::vector<double> curvature;  // smoothed heading increment per row, index at(r)
  std::vector<double> heading;    // DR heading relative to row base (cumulative), same index
  std::vector<double> raw_curvature;  // the smoothed heading increments before the clamp
  double readout_variance = 0.0;      // of the white noise on the recorded heading [rad^2]
  int smoothing_rows = 1;             // of the box filter on the heading increments
  int base = 0;
  int j0 = 0, j1 = 0;
  bool comparable = false;  // long enough and a search of more than one offset
  // The old pass in another drive (a prior map's, rows far before): the rows [base, old_end]
  // then [new_base, j1], each with its own cumulative heading (only differences along a pass
  // and their variation are read); else one span from base (new_base = old_end + 1).
  int old_end = 0, new_base = 0;

  // The index of row r: in [base, old_end] or [new_base, j1].
  int at(int r) const { return r <= old_end ? r - base : r - new_base + (old_end - base + 1); }
  // Whether row r has an entry.
  bool has(int r) const { return r >= base && r <= j1 && (r <= old_end || r >= new_base); }
  double kappa(int r) const { return curvature[at(r)]; }
  double roll(int r) const { return (*rows)[r].roll; }
  int n() const { return j1 - j0 + 1; }

  // SSR of the roll and of the curvature at offset D, each about its mean difference: the roll's
  // is the two passes' roll offset, the curvature's the difference of their gyro biases, which
  // drifts along the old pass (a Gauss-Markov bias) and, left in, made the SSR slope steadily
  // across a straight road's search and the minimum run to the window's edge (`campus`: 37 % of
  // the located offsets more than 5 m off, most on the boundary).
  void Residuals(int d, double* ssr_roll, double* ssr_curv) const {
    double s = 0.0, s2 = 0.0, k = 0.0, k2 = 0.0;
    for (int j = j0; j <= j1; ++j) {
      const double dr = roll(j) - roll(j - d);
      const double dk = kappa(j) - kappa(j - d);
      s += dr;
      s2 += dr * dr;
      k += dk;
      k2 += dk * dk;
    }
    const int count = n();
    *ssr_roll = std::max(s2 - s * s / count, 0.0) + count * kRollFloorRad * kRollFloorRad;
    *ssr_curv = std::max(k2 - k * k / count, 0.0) + count * kCurvatureFloorRad * kCurvatureFloorRad;
  }
  // Pearson correlation of the two passes' roll over the profile (0 where either is flat).
  double RollCorrelation(int d) const {
    const double r = backend::RollCorrelation(*rows, j1, j1 - d, n());
    return std::isfinite(r) ? r : 0.0;
  }
  double CurvatureRms(int d) const {
    double k2 = 0.0;
    for (int j = j0; j <= j1; ++j) {
      const double dk = kappa(j) - kappa(j - d);
      k2 += dk * dk;
    }
    return std::sqrt(k2 / n());
  }
  double CurvatureSignalStd() const {  // of the new pass itself, about its mean
    double k = 0.0, k2 = 0.0;
    for (int j = j0; j <= j1; ++j) {
      k += kappa(j);
      k2 += kappa(j) * kappa(j);
    }
    return std::sqrt(std::max(k2 / n() - (k / n()) * (k / n()), 0.0));
  }
  double CurvatureSignalRms() const {  // of the new pass itself
    double k2 = 0.0;
    for (int j = j0; j <= j1; ++j) k2 += kappa(j) * kappa(j);
    return std::sqrt(k2 / n());
  }
  // Sum of squares of y(j) over the profile's rows about its least-squares line in j.
  template <typename Series>
  double DetrendedSumOfSquares(const Series& y) const {
    const int count = n();
    double st = 0.0, stt = 0.0, sy = 0.0, sty = 0.0, syy = 0.0;
    for (int j = j0; j <= j1; ++j) {
      const double t = j - j0, v = y(j);
      st += t;
      stt += t * t;
      sy += v;
      sty += t * v;
      syy += v * v;
    }
    const double vt = stt - st * st / count, vy = syy - sy * sy / count;
    const double cty = sty - st * sy / count;
    return std::max(vt > 0.0 ? vy - cty * cty / vt : vy, 0.0);
  }
  // RMS variation of the passes' DR heading difference at integer offset d over rows
  // [s - w, s + w] of the new pass (clipped to the profile) about its value at s: the drift
  // between the passes is nearly constant over a few metres, a different line is not.
  double LocalHeadingVariation(int s, int d, int w) const {
    if (w <= 0 || s < j0 || s > j1) return 0.0;
    const double here = heading[at(s)] - heading[at(s - d)];
    double sum = 0.0;
    int count = 0;
    for (int j = std::max(s - w, j0); j <= std::min(s + w, j1); ++j) {
      const double y = heading[at(j)] - heading[at(j - d)] - here;
      sum += y * y;
      ++count;
    }
    return count > 0 ? std::sqrt(sum / count) : 0.0;
  }
  // Std of the read-out noise on the smoothed heading increments [rad/row].
  double CurvatureNoise() const { return std::sqrt(2.0 * readout_variance) / smoothing_rows; }
  // RMS of the new pass's DR heading over the profile about its linear trend: how much the path
  // bends there (0 on a straight road, whatever the drift), less the white read-out noise of the
  // recorded heading (which alone reads as a bend of its own std).
  double BendRms() const {
    const double ss = DetrendedSumOfSquares([&](int j) { return heading[at(j)]; }) / n();
    return std::sqrt(std::max(ss - readout_variance, 0.0));
  }
  void Series(int d, std::vector<double>* roll_diff, std::vector<double>* curv_diff) const {
    roll_diff->clear();
    curv_diff->clear();
    for (int j = j0; j <= j1; ++j) {
      roll_diff->push_back(roll(j) - roll(j - d));
      curv_diff->push_back(kappa(j) - kappa(j - d));
    }
    double mean = 0.0;
    for (double v : *curv_diff) mean += v;
    mean /= std::max<size_t>(curv_diff->size(), 1);
    for (double& v : *curv_diff) v -= mean;
  }
};

// Mean row step of the revisit's rows (0.5 m in Wheel-INS files).
double MeanRowStep(const std::vector<common::DrRow>& rows, int i0, int i1) {
  double step = 0.0;
  for (int r = std::max(i0, 1); r <= i1; ++r) step += rows[r].distance;
  step = i1 >= std::max(i0, 1) ? step / (i1 - std::max(i0, 1) + 1) : rows[i1].distance;
  if (!(step > 0.0)) step = 0.5;
  return step;
}

// The integer offsets searched, [d_min, d_max] about d0, the closures' median offset.
struct SearchWindow {
  int d0 = 0, lag = 0, d_min = 0, d_max = 0;
  // The along std where the profiles do not locate D: the DR drift between the passes bounds
  // the particle's misplacement.
  double fallback_std_m = 0.0;
  int count() const { return d_max - d_min + 1; }
};

// The offsets within +-half_width_rows of `center_rows`.
SearchWindow Search(const RevisitModelOptions& options, double center_rows, int half_width_rows,
                    double step) {
  SearchWindow w;
  w.d0 = static_cast<int>(std::lround(center_rows));
  w.lag = half_width_rows;
  w.fallback_std_m =
      std::max(options.fallback_along_std_m, options.fallback_along_fraction * w.d0 * step);
  w.d_min = std::max(w.d0 - w.lag, 1);
  w.d_max = w.d0 + w.lag;
  return w;
}

// One span [first, last] of the profiles from `first` (cumulative heading; the box filter reads
// rows up to `last` and from `first`, clamped to row 1) appended to p's arrays.
void AppendProfileSpan(const std::vector<common::DrRow>& rows, int first, int last,
                       const RevisitModelOptions& options, Profiles* p) {
  const int h = p->smoothing_rows / 2;
  std::vector<double> prefix(last - first + 2, 0.0);  // prefix[r - first + 1] = sum up to r
  for (int r = first; r <= last; ++r) {
    prefix[r - first + 1] = prefix[r - first] + (r >= 1 ? rows[r].heading_increment : 0.0);
  }
  for (int r = first; r <= last; ++r) p->heading.push_back(prefix[r - first + 1]);
  for (int r = first; r <= last; ++r) {
    const int lo = std::max({r - h, first, 1}), hi = std::min(r + h, last);
    // Clamped: a tight turn (a robot's U-turn turns tens of degrees per row, and differently
    // on every lap) must not outweigh the rest of the profile; its start and end still show.
    const double raw =
        hi >= lo ? (prefix[hi - first + 1] - prefix[lo - first]) / (hi - lo + 1) : 0.0;
    const double clamp = options.curvature_clamp_rad;
    p->raw_curvature.push_back(raw);
    p->curvature.push_back(std::clamp(raw, -clamp, clamp));
  }
}

// Profiles: rows [j0, i1] of the new pass against [j0 - D, i1 - D] of the old one. Heading
// increments exist from row 1 on (row 0 holds the absolute heading); smoothing reaches h rows.
// `split`: the old pass lies in another drive (Profiles::old_end).
Profiles MakeProfiles(const std::vector<common::DrRow>& rows, int i0, int i1,
                      const SearchWindow& w, const RevisitModelOptions& options, bool split) {
  Profiles p;
  p.readout_variance =
      HeadingReadoutVariance(rows, std::max(i0 - options.profile_margin_rows, 0), i1);
  p.smoothing_rows = std::max(options.curvature_smoothing_rows, 1);
  const int h = p.smoothing_rows / 2;
  p.rows = &rows;
  p.j1 = i1;
  p.j0 = std::max(i0 - options.profile_margin_rows, w.d_max + 1 + h);
  p.comparable = p.j0 + 8 <= p.j1 && w.d_min < w.d_max;
  if (!p.comparable) return p;
  p.base = p.j0 - w.d_max - h;
  // The old pass's rows the search reads (a match's next row, ConstraintRows and AddConstraints,
  // included), its box filter's rows after them; the new pass's from its box filter's first.
  const int old_last = p.j1 - w.d_min + 2;
  if (split && old_last + h + 1 < p.j0 - h) {
    p.old_end = old_last;
    p.new_base = p.j0 - h;
    AppendProfileSpan(rows, p.base, old_last + h, options, &p);
    // (The box filter's rows after old_last have no entry: they are not read.)
    p.heading.resize(old_last - p.base + 1);
    p.raw_curvature.resize(old_last - p.base + 1);
    p.curvature.resize(old_last - p.base + 1);
    AppendProfileSpan(rows, p.new_base, i1, options, &p);
  } else {
    p.old_end = i1;
    p.new_base = i1 + 1;
    AppendProfileSpan(rows, p.base, i1, options, &p);
  }
  return p;
}

// The profile log-likelihood L(d) over the search window and its minimum.
struct Likelihood {
  std::vector<double> ssr_r, ssr_k, cost;  // per offset d_min + index
  bool use_curvature = false;
  int k = 0;  // index of the minimum
};

Likelihood ProfileLikelihood(const Profiles& p, const SearchWindow& w) {
  const int count = w.count();
  Likelihood l;
  l.ssr_r.resize(count);
  l.ssr_k.resize(count);
  l.cost.resize(count);
  for (int d = w.d_min; d <= w.d_max; ++d) {
    p.Residuals(d, &l.ssr_r[d - w.d_min], &l.ssr_k[d - w.d_min]);
  }
  const auto minimise = [&](double tau_r, double tau_k) {
    const double n = p.n();
    for (int k = 0; k < count; ++k) {
      l.cost[k] = 0.5 * n / tau_r * std::log(l.ssr_r[k]) + 0.5 * n / tau_k * std::log(l.ssr_k[k]);
    }
    return static_cast<int>(std::min_element(l.cost.begin(), l.cost.end()) - l.cost.begin());
  };
  // The curvature counts only where the path bends within the profile. On a straight road the
  // smoothed heading increments hold noise and the wheel-rotation jitter (periodic in the
  // distance travelled): matching its phase between two passes located offsets 45 m off the
  // truth on `campus`, against a clear roll minimum. A bend shows in the DR heading itself:
  // its RMS about the straight-line trend over the profile, where jitter and noise average out.
  // Nor where the read-out noise on the smoothed increments (sqrt(2) sigma / m) rivals the
  // curvature's own variation.
  l.use_curvature = p.BendRms() > kMinBendRad &&
                    p.CurvatureSignalStd() > kMinCurvatureSnr * p.CurvatureNoise();
  const double off = std::numeric_limits<double>::infinity();
  const int first = minimise(1.0, l.use_curvature ? 1.0 : off);
  std::vector<double> roll_diff, curv_diff;
  p.Series(w.d_min + first, &roll_diff, &curv_diff);
  const double tau_r = AutocorrelationTime(roll_diff);
  const double tau_k = l.use_curvature ? AutocorrelationTime(curv_diff) : off;
  l.k = minimise(tau_r, tau_k);
  return l;
}

// The located offset (sub-row, from a parabola through the minimum) and its std, into
// *offset_rows and *std_m; false (and nothing written) where the minimum is flat or on the
// search's boundary, does not narrow the search, or its std exceeds the fallback.
bool LocateOffset(const Likelihood& l, const SearchWindow& w, double step,
                  const RevisitModelOptions& options, double* offset_rows, double* std_m) {
  const int k = l.k, count = w.count();
  const std::vector<double>& cost = l.cost;
  if (!(k > 0 && k + 1 < count)) return false;
  const double c = cost[k - 1] - 2.0 * cost[k] + cost[k + 1];
  if (!(c > 0.0)) return false;
  const double delta = std::clamp(0.5 * (cost[k - 1] - cost[k + 1]) / c, -0.5, 0.5);
  // The spread of exp(-L) over the whole search (a second minimum widens it), and at least the
  // local curvature's.
  const double variance = std::max(LikelihoodSpread(cost, k), 1.0 / c);
  const double std_located_m =
      std::max(options.lag_std_scale * std::sqrt(variance) * step, options.min_along_std_m);
  // Located: the profiles narrow the offset well below the search window's own spread (uniform
  // over +-lag: lag / sqrt 3) and below the fallback. And the best offset must explain the
  // profiles much better than a typical one: noise alone (a flat road, white roll) also has a
  // sharp minimum somewhere, at a random place.
  std::vector<double> sorted_r = l.ssr_r, sorted_k = l.ssr_k;
  std::nth_element(sorted_r.begin(), sorted_r.begin() + count / 2, sorted_r.end());
  std::nth_element(sorted_k.begin(), sorted_k.begin() + count / 2, sorted_k.end());
  const double contrast = l.use_curvature ? std::min(l.ssr_r[k] / sorted_r[count / 2],
                                                     l.ssr_k[k] / sorted_k[count / 2])
                                          : l.ssr_r[k] / sorted_r[count / 2];
  const bool narrowed =
      std::sqrt(variance) < 0.5 * w.lag / std::sqrt(3.0) && contrast < kMaxResidualRatio;
  if (!(narrowed && std_located_m <= w.fallback_std_m)) return false;
  *offset_rows = w.d_min + k + delta;
  *std_m = std_located_m;
  return true;
}

// Step 3: the profiles at the best integer offset d must support the revisit (else it is
// inconsistent, with the reason).
void CheckConsistency(const Profiles& p, int d, const RevisitModelOptions& options,
                      RevisitEstimate* out) {
  out->roll_correlation = p.RollCorrelation(d);
  out->curvature_rms_rad = p.CurvatureRms(d);
  if (out->roll_correlation < options.min_roll_correlation) {
    out->inconsistent = true;
    out->reason = "roll correlation " + std::to_string(out->roll_correlation) + " below " +
                  std::to_string(options.min_roll_correlation);
  } else if (out->curvature_rms_rad > options.max_curvature_rms_rad &&
             out->curvature_rms_rad > 0.5 * p.CurvatureSignalRms()) {
    // Paths of different shape: the residual exceeds the floor AND half the new pass's own
    // curvature signal (tight robot turns make any residual large in absolute terms).
    out->inconsistent = true;
    out->reason = "paths differ in shape (curvature RMS " +
                  std::to_string(common::RadToDeg(out->curvature_rms_rad)) + " deg per row)";
  }
}

// The rows [begin, end) of the drive that holds `row`: with prior maps (RevisitModelOptions::
// prior_map_starts) one map drive, the rows before the first, or this drive; else every row.
std::pair<int, int> DriveOf(const RevisitModelOptions& options, int row) {
  const std::vector<int>& starts = options.prior_map_starts;
  const auto next = std::upper_bound(starts.begin(), starts.end(), row);
  const int begin = next == starts.begin() ? 0 : *(next - 1);
  const int end = next == starts.end() ? std::numeric_limits<int>::max() : *next;
  return {begin, end};
}

// The rows of the new pass that get a constraint: every sample_spacing_rows along the revisit
// [i0, i1] (anchored at its first closure), and its last row if far enough from the last.
std::vector<int> ConstraintRows(const Profiles& p, int i0, int i1, double offset_rows,
                                const RevisitModelOptions& options,
                                const std::pair<int, int>& old_drive) {
  std::vector<int> samples;
  const int spacing = std::max(options.sample_spacing_rows, 1);
  for (int s = i0; s <= i1; s += spacing) samples.push_back(s);
  if (i1 - samples.back() >= spacing / 2) samples.push_back(i1);
  // A sample in a tight turn (either pass turning more than the clamp per row) is moved to the
  // calmest row within half a spacing: there an along-track error is a large heading error and
  // two passes' lines differ most. Samples with no calm row nearby are left out.
  const auto turning = [&](int s) {
    if (!p.comparable) return 0.0;
    const double m = s - offset_rows;
    const int b = static_cast<int>(std::floor(m)) + 1;
    if (!p.has(s) || !p.has(b)) return 0.0;
    return std::max(std::abs(p.raw_curvature[p.at(s)]), std::abs(p.raw_curvature[p.at(b)]));
  };
  std::vector<int> valid;
  for (int s : samples) {
    int chosen = s;
    if (turning(s) > options.curvature_clamp_rad) {
      chosen = -1;
      double calmest = options.curvature_clamp_rad;
      for (int t = std::max(s - spacing / 2, i0); t <= std::min(s + spacing / 2, i1); ++t) {
        const double k = turning(t);
        if (k <= calmest) {
          calmest = k;
          chosen = t;
        }
      }
    }
    if (chosen < 0 || (!valid.empty() && chosen <= valid.back())) continue;
    // The old pass's two rows about the match, within the drive it matched and before `chosen`.
    const double m = chosen - offset_rows;
    if (m >= old_drive.first && std::floor(m) + 1 < std::min(chosen, old_drive.second)) {
      valid.push_back(chosen);
    }
  }
  return valid;
}

// Step 4: a constraint at each of `samples` (ConstraintRows) at the estimate's offset and std.
void AddConstraints(const std::vector<int>& samples, const Profiles& p, const SearchWindow& w,
                    double step, const std::vector<common::DrRow>& rows,
                    const RevisitModelOptions& options, RevisitEstimate* out) {
  const int share = static_cast<int>(samples.size());
  const double middle = samples.empty() ? 0.0 : 0.5 * (samples.front() + samples.back());
  const double sa = out->offset_std_m, sc = options.cross_track_std_m;
  // Heading: the floor. (Adding the std of the passes' DR heading difference about its trend
  // over the profile made the robot route 1.05 -> 2.17 m and circuit 1.13 -> 3.31 m.)
  const double sh = options.heading_std_rad;
  // The integer offset at which the passes' DR headings are compared.
  const int d_line = std::clamp(static_cast<int>(std::lround(out->offset_rows)), w.d_min, w.d_max);
  for (int s : samples) {
    const double m = s - out->offset_rows;
    const int b = static_cast<int>(std::floor(m));
    const double f = m - b;
    const double d = rows[b + 1].distance, dphi = rows[b + 1].heading_increment;
    RevisitConstraint rc;
    rc.share = share;
    rc.matched_position = m;
    rc.constraint.from = b;
    rc.constraint.to = s;
    rc.constraint.is_loop = true;
    rc.constraint.measurement = {f * d * std::cos(0.5 * f * dphi), f * d * std::sin(0.5 * f * dphi),
                                 f * dphi};
    // Curvature of the old pass at the match [rad/m]: an along error there is a heading error.
    double kappa = 0.0;
    if (p.comparable && p.has(b + 1)) {
      kappa = p.kappa(b + 1) / step;
    } else if (d > 0.0) {
      kappa = dphi / d;
    }
    // An along error e is (e, 0, kappa e) in (along, cross, heading).
    const auto along_error = [kappa](double variance) {
      Eigen::Matrix3d e;
      e << variance, 0.0, kappa * variance, 0.0, 0.0, 0.0, kappa * variance, 0.0,
          kappa * kappa * variance;
      return e;
    };
    const Eigen::Matrix3d along = along_error(sa * sa);
    // The revisit's own errors, shared by its constraints: the lateral offset of the two passes
    // and the drift of the along offset away from the revisit's middle.
    const double drift = options.along_drift_fraction * std::abs(s - middle) * step;
    Eigen::Matrix3d span_errors = along_error(drift * drift);
    span_errors(1, 1) += sc * sc;
    const Eigen::Matrix3d shared = along + span_errors;
    // Where the passes take different lines (out of a tight turn) their true headings differ.
    const double line =
        p.comparable ? p.LocalHeadingVariation(s, d_line, options.heading_window_rows) : 0.0;
    Eigen::Matrix3d own = Eigen::Matrix3d::Zero();
    own(2, 2) = sh * sh + line * line;
    const Eigen::Matrix3d marginal = shared + own;
    rc.marginal_std = marginal.diagonal().cwiseSqrt();
    rc.along_covariance = along;
    const Eigen::Matrix3d graph = share * along + share * span_errors + own;
    const Eigen::Matrix3d information = graph.inverse();
    rc.constraint.information = 0.5 * (information + information.transpose());
    out->constraints.push_back(rc);
  }
}

}  // namespace

std::vector<RevisitSpan> GroupRevisits(const std::vector<common::LoopClosure>& closures,
                                       const RevisitModelOptions& options) {
  RevisitGrouping grouping;
  grouping.Update(closures, 0, options);
  return grouping.spans();
}

void RevisitGrouping::Update(const std::vector<common::LoopClosure>& closures, size_t keep,
                             const RevisitModelOptions& options, bool one_per_closure) {
  const size_t n = closures.size();
  keep = std::min({keep, n, rows_.size()});
  changed_.clear();
  Truncate(keep);
  std::vector<int> open;
  if (!one_per_closure) open = OpenSpans(options);
  for (size_t j = keep; j < n; ++j) {
    const common::LoopClosure& c = closures[j];
    const int offset = c.row - c.matched_row;
    int best = one_per_closure ? -1 : JoinedSpan(c.row, offset, options, &open);
    if (best >= 0) {
      spans_[best].members.push_back(static_cast<int>(j));
    } else {
      spans_.push_back({{static_cast<int>(j)}});
      best = static_cast<int>(spans_.size()) - 1;
      if (!one_per_closure) open.push_back(best);
    }
    rows_.push_back(c.row);
    offsets_.push_back(offset);
    span_of_.push_back(best);
    changed_.push_back(best);
  }
  std::sort(changed_.begin(), changed_.end());
  changed_.erase(std::unique(changed_.begin(), changed_.end()), changed_.end());
  while (!changed_.empty() && changed_.back() >= static_cast<int>(spans_.size())) {
    changed_.pop_back();
  }
}

void RevisitGrouping::Truncate(size_t keep) {
  // Take the closures after `keep` out of their spans (newest first: each is its span's last).
  for (size_t j = rows_.size(); j-- > keep;) {
    RevisitSpan& span = spans_[span_of_[j]];
    span.members.pop_back();
    changed_.push_back(span_of_[j]);
  }
  // Spans that began after `keep` are the last ones (spans are ordered by their first member).
  while (!spans_.empty() && spans_.back().members.empty()) spans_.pop_back();
  rows_.resize(keep);
  offsets_.resize(keep);
  span_of_.resize(keep);
}

std::vector<int> RevisitGrouping::OpenSpans(const RevisitModelOptions& options) const {
  // The revisits open after the last closure kept: those with a closure within max_gap_rows of
  // it (GroupRevisits closes a revisit for good once a closure comes more than that after its
  // last), in span order as GroupRevisits keeps them.
  std::vector<int> open;
  const size_t keep = rows_.size();
  if (keep == 0) return open;
  const int threshold = rows_[keep - 1] - options.max_gap_rows;
  for (size_t j = keep; j-- > 0 && rows_[j] >= threshold;) open.push_back(span_of_[j]);
  std::sort(open.begin(), open.end());
  open.erase(std::unique(open.begin(), open.end()), open.end());
  return open;
}

// A revisit against a prior map (RevisitModelOptions::prior_map_starts) ends after this many rows
// (100 m): two Wheel-INS drives' distance scales differ (about 1 % in the simulator), so a long
// revisit's offset drifts along it, while a short one locates its offset from less profile
// (100 to 600 rows and no end measured: docs/experiments/prior-map.md).
constexpr int kPriorMapRevisitRows = 200;

int RevisitGrouping::JoinedSpan(int row, int offset, const RevisitModelOptions& options,
                                std::vector<int>* open) const {
  int best = -1, best_jump = options.max_offset_jump_rows + 1;
  // (Its old pass in another drive: a map drive's closures against its own rows are its laps.)
  const bool against_map = !options.prior_map_starts.empty() &&
                           DriveOf(options, row) != DriveOf(options, row - offset);
  for (size_t q = 0; q < open->size();) {
    const int tail = spans_[(*open)[q]].last();
    const int head = spans_[(*open)[q]].first();
    if (row - rows_[tail] > options.max_gap_rows ||
        (against_map && row - rows_[head] > kPriorMapRevisitRows) ||
        (!options.prior_map_starts.empty() &&
         DriveOf(options, rows_[tail]) != DriveOf(options, row))) {  // (a joint solve's drives)
      open->erase(open->begin() + static_cast<long>(q));  // closed for good
      continue;
    }
    const int jump = std::abs(offset - offsets_[tail]);
    if (jump < best_jump) {
      best_jump = jump;
      best = (*open)[q];
    }
    ++q;
  }
  return best;
}

namespace {

RevisitEstimate Estimate(const std::vector<common::LoopClosure>& closures, const RevisitSpan& span,
                         const std::vector<common::DrRow>& rows,
                         const RevisitModelOptions& options, const double* center_offset_rows,
                         int half_width_rows) {
  RevisitEstimate out;
  const int i0 = closures[span.first()].row, i1 = closures[span.last()].row;
  out.first_row = i0;
  out.last_row = i1;
  out.num_closures = span.size();
  out.initial_offset_rows = MedianOffset(closures, span);
  out.offset_rows = out.initial_offset_rows;
  const double step = MeanRowStep(rows, i0, i1);
  out.row_step_m = step;
  // Step 2 (the file comment of revisit_model.h): the search window (about the closures' median
  // offset, +-lag_fraction of it, or where the caller says), the two passes' profiles over it,
  // and D where their likelihood locates it.
  const double center =
      center_offset_rows != nullptr ? *center_offset_rows : out.initial_offset_rows;
  const int half_width =
      center_offset_rows != nullptr
          ? half_width_rows
          : static_cast<int>(std::lround(SearchHalfWidthRows(options, std::lround(center))));
  const SearchWindow window = Search(options, center, half_width, step);
  const Profiles p = MakeProfiles(rows, i0, i1, window, options,
                                  DriveOf(options, closures[span.first()].matched_row) !=
                                      DriveOf(options, i0));
  out.compared = p.comparable;
  if (p.comparable) {
    const Likelihood likelihood = ProfileLikelihood(p, window);
    out.located =
        LocateOffset(likelihood, window, step, options, &out.offset_rows, &out.offset_std_m);
    // Step 3: the consistency gates at the best integer offset.
    CheckConsistency(p, window.d_min + likelihood.k, options, &out);
  }
  // Step 2 where the profiles do not locate D: the median offset with the fallback std.
  if (!out.located) {
    out.offset_rows = out.initial_offset_rows;
    out.offset_std_m = window.fallback_std_m;
  }
  // Step 4: the constraints along the revisit.
  AddConstraints(ConstraintRows(p, i0, i1, out.offset_rows, options,
                                DriveOf(options, closures[span.first()].matched_row)),
                 p, window, step, rows, options, &out);
  return out;
}

}  // namespace

double LikelihoodSpread(const std::vector<double>& cost, int k) {
  double mass = 0.0, mean = 0.0, second = 0.0;
  for (int q = 0; q < static_cast<int>(cost.size()); ++q) {
    const double weight = std::exp(-(cost[q] - cost[k]));
    mass += weight;
    mean += weight * q;
    second += weight * q * q;
  }
  mean /= mass;
  return std::max(second / mass - mean * mean, 0.0);
}

RevisitEstimate EstimateRevisit(const std::vector<common::LoopClosure>& closures, RevisitSpan span,
                                const std::vector<common::DrRow>& rows,
                                const RevisitModelOptions& options) {
  return Estimate(closures, span, rows, options, nullptr, 0);
}

RevisitEstimate EstimateRevisitAt(const std::vector<common::LoopClosure>& closures,
                                  const RevisitSpan& span, const std::vector<common::DrRow>& rows,
                                  const RevisitModelOptions& options, double center_offset_rows,
                                  int half_width_rows) {
  return Estimate(closures, span, rows, options, &center_offset_rows, half_width_rows);
}

std::vector<double> OffsetLikelihood(const std::vector<common::LoopClosure>& closures,
                                     const RevisitSpan& span,
                                     const std::vector<common::DrRow>& rows,
                                     const RevisitModelOptions& options, int half_width_rows) {
  const int i0 = closures[span.first()].row, i1 = closures[span.last()].row;
  const SearchWindow window = Search(options, MedianOffset(closures, span), half_width_rows,
                                     MeanRowStep(rows, i0, i1));
  // Offsets below 1 (the old pass would be the new one) are outside every window.
  if (window.d_min != window.d0 - half_width_rows) return {};
  const Profiles p = MakeProfiles(rows, i0, i1, window, options,
                                  DriveOf(options, closures[span.first()].matched_row) !=
                                      DriveOf(options, i0));
  if (!p.comparable) return {};
  return ProfileLikelihood(p, window).cost;
}

}  // namespace wheelslam::backend
