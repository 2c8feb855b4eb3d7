// The odometry's heading noise measured by the run's own revisits (no ground truth needed).
//
// Each revisit the graph keeps says how far the DR's heading drifted between its two passes: at
// its middle constraint (rows a < b, measured relative heading z, std sqrt(R)) the innovation
//   nu = Wrap(psi_b - psi_a - z)          (psi: the DR heading)
// has, under the odometry model, the variance f P + R with
//   P = sum over rows a+1..b of sigma_h^2 + (sigma_c L)^2
// (sigma_h the per-row heading std, floor included; sigma_c the heading-rate bias prior; L the
// distance driven from a to b). f = 1 when the model fits the DR; the maximum-likelihood f over
// the revisits is the variance factor, what evaluation/odometry_check.py computes from a run's
// files (the same estimator). Every solve that frees all nodes (the first laps', one per 25 % of
// growth, and the final one) scales the odometry's heading variances (per row and the bias prior)
// by the factor where the revisits determine it (OdometryScaleOf): a Wheel-INS that drifts less
// than the configured noise gets the tighter model its revisits show, and the final solve starts
// from a solution of (nearly) its own model.
#pragma once

#include <vector>

#include "backend/pass_pairs.h"

namespace wheelslam::backend {

/// Calibrations of the scaling (docs/experiments/backend-odometry-from-revisits.md): revisits
/// of the same pair of passes share their drift, so the factor needs this many distinct pass
/// pairs (below it the configured noise stays) ...
constexpr int kMinCalibrationPassPairs = 3;
/// ... the configured model (f = 1) must lie beyond this many sigmas of ln f: on real Seq. 1 the
/// factor is 0.38-0.64 with ln f +-0.6, and tightening there took a seed's smoothed output
/// above its best particle (0.48 -> 1.17 m lap consistency), while the simulated low-drift
/// Wheel-INS (f 0.02-0.09 over 30 pass pairs) is beyond it by far ...
constexpr double kCalibrationSigmas = 2.0;
/// ... and is clamped to [kMinHeadingVarianceFactor, 1]: the model is only tightened (a wider
/// one let lanes and wrong minima pull on `circuit`), at most to 1/50 of its variance.
constexpr double kMinHeadingVarianceFactor = 0.02;
/// During the run the odometry follows the factor in steps of this much in ln f (each step
/// rebuilds the odometry and snaps every loop again); the final solve takes the estimate.
constexpr double kRecalibrationLogStep = 0.2;

/// One revisit's heading innovation.
struct HeadingInnovation {
  int new_row = 0;                    ///< b, the middle constraint's row on the newer pass
  int offset_rows = 0;                ///< b - a
  double innovation_rad = 0.0;        ///< nu
  double model_variance = 0.0;        ///< P at f = 1 [rad^2]
  double measurement_variance = 0.0;  ///< R [rad^2]
};

struct VarianceFactor {
  double factor = 1.0;    ///< the maximum-likelihood f (1 without innovations)
  double log_std = 0.0;   ///< +-1 sigma of ln f, the information scaled to the pass pairs
  int revisits = 0;
  int pass_pairs = 0;
  bool at_search_bound = false;  ///< f at the end of the search range [1e-3, 1e3]: undetermined
};

/// Revisits grouped into pass pairs (pass_pairs.h, ContinuesPassPair), in the order of their new
/// row (then offset).
int CountPassPairs(std::vector<HeadingInnovation> innovations);

/// The maximum-likelihood variance factor of the innovations (a grid over ln f in [-7, 7], then
/// golden-section refinement).
VarianceFactor EstimateVarianceFactor(const std::vector<HeadingInnovation>& innovations);

/// The factor the final solve applies to the odometry's heading variances: the estimate clamped
/// to [kMinHeadingVarianceFactor, 1] where at least kMinCalibrationPassPairs pass pairs
/// determine it (not at the search bound) and reject f = 1 at kCalibrationSigmas, else 1.
double OdometryScaleOf(const VarianceFactor& estimate);

}  // namespace wheelslam::backend
