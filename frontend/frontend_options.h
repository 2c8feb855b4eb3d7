// Options of the Wheel-SLAM front-end (frontend-reference.md); defaults are the reference's
// Seq. 1 configuration. Angles in radians here; the YAML keys say _deg and are converted at load.
#pragma once

#include <cstdint>
#include <string>

#include "common/angles.h"

namespace wheelslam::frontend {

/// How an accepted loop closure raises a particle's weight.
enum class WeightUpdate {
  kReference,  ///< the implementation: w *= exp(rms(V) * n_above / W)
  kPaper,      ///< the paper's eq. (7): w *= (n_above / W) * exp(rms(V))
};

struct MotionOptions {
  /// Std of the distance noise as a fraction of the step [-], >= 0 (0.05: 0.025 m on 0.5 m).
  double distance_std_ratio = 0.05;
  /// Std of the heading-increment noise [rad], >= 0 (0.05 deg).
  double heading_increment_std = common::DegToRad(0.05);
};

struct LoopOptions {
  /// Roll samples compared per sequence L [rows], >= 2 (100 = 50 m at 0.5 m rows).
  int sequence_length = 100;
  /// Correlation window W [rows], >= 1.
  int window = 5;
  /// Pearson correlation threshold C_thr, in [-1, 1).
  double correlation_threshold = 0.4;
  /// Accepted only when more than this many window slots exceed the threshold, in [0, W).
  int min_count_above = 2;
  /// A cell is a revisit candidate only this long after its last visit [s], >= 0.
  double revisit_min_interval_s = 30.0;
  /// Heading gate between now and the cell's entry heading [rad], in (0, pi].
  double max_heading_difference = common::DegToRad(30.0);
};

/// Where the drive starts (input.initial_pose): every particle at (north, east) with the initial
/// heading, or, with a std > 0, each particle draws its own start about it (a drive localized in a
/// prior map starts from a pose known roughly). All 0: the reference's start at the origin.
struct StartOptions {
  double north_m = 0.0;  ///< [m], finite
  double east_m = 0.0;   ///< [m], finite
  double north_std_m = 0.0;  ///< >= 0
  double east_std_m = 0.0;   ///< >= 0
  double heading_std = 0.0;  ///< [rad], >= 0
  bool drawn() const { return north_std_m > 0.0 || east_std_m > 0.0 || heading_std > 0.0; }
};

struct FrontendOptions {
  /// Number of particles N, >= 1.
  int particles = 100;
  /// Seed of the particle filter's random draws (separate from any simulation seed).
  uint64_t seed = 1;
  /// Resample when Neff < ratio * N; ratio in [0, 1].
  double resample_neff_ratio = 0.5;
  /// The reference keeps the parents' unnormalised weights after resampling (false).
  bool reset_weights_after_resampling = false;
  WeightUpdate weight_update = WeightUpdate::kReference;
  MotionOptions motion;
  /// Grid cell size g [m], > 0.
  double cell_size_m = 1.5;
  LoopOptions loop;
  /// Threads for the particle loop: 0 = one per core (at most 4), 1 = single-threaded. The
  /// result does not depend on it; fewer than 256 particles per thread run single-threaded.
  int threads = 0;
  /// Initial heading h0 of every particle [rad], finite.
  double initial_heading = 0.0;
  /// The start position and the start pose's uncertainty.
  StartOptions start;

  /// Throws common::ConfigError naming the config key, the value and the broken constraint.
  void Validate() const;
};

}  // namespace wheelslam::frontend
