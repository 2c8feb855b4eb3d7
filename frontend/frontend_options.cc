#include "frontend/frontend_options.h"

#include <cmath>
#include <sstream>

#include "common/error.h"

namespace wheelslam::frontend {
namespace {

void Check(bool ok, const char* key, double value, const char* constraint) {
  if (ok) return;
  std::ostringstream msg;
  msg.precision(10);
  msg << "key " << key << " = " << value << ": " << constraint;
  throw common::ConfigError(msg.str());
}

}  // namespace

void FrontendOptions::Validate() const {
  Check(particles >= 1, "frontend.particles", particles, "must be >= 1");
  Check(particles <= 10000000, "frontend.particles", particles, "must be <= 10000000");
  Check(resample_neff_ratio >= 0.0 && resample_neff_ratio <= 1.0, "frontend.resample_neff_ratio",
        resample_neff_ratio, "must be in [0, 1]");
  Check(std::isfinite(motion.distance_std_ratio) && motion.distance_std_ratio >= 0.0 &&
            motion.distance_std_ratio < 1.0,
        "frontend.motion.distance_std_ratio", motion.distance_std_ratio, "must be in [0, 1)");
  Check(std::isfinite(motion.heading_increment_std) && motion.heading_increment_std >= 0.0 &&
            motion.heading_increment_std < common::kPi,
        "frontend.motion.heading_increment_std_deg", common::RadToDeg(motion.heading_increment_std),
        "must be in [0, 180)");
  Check(std::isfinite(cell_size_m) && cell_size_m > 0.0, "frontend.map.cell_size_m", cell_size_m,
        "must be > 0");
  Check(loop.sequence_length >= 2, "frontend.loop.sequence_length", loop.sequence_length,
        "must be >= 2");
  Check(loop.window >= 1 && loop.window <= 10000, "frontend.loop.window", loop.window,
        "must be in [1, 10000]");
  Check(loop.correlation_threshold >= -1.0 && loop.correlation_threshold < 1.0,
        "frontend.loop.correlation_threshold", loop.correlation_threshold, "must be in [-1, 1)");
  Check(loop.min_count_above >= 0 && loop.min_count_above < loop.window,
        "frontend.loop.min_count_above", loop.min_count_above,
        "must be in [0, window) (accepted when the count is strictly greater)");
  Check(std::isfinite(loop.revisit_min_interval_s) && loop.revisit_min_interval_s >= 0.0,
        "frontend.loop.revisit_min_interval_s", loop.revisit_min_interval_s, "must be >= 0");
  Check(loop.max_heading_difference > 0.0 && loop.max_heading_difference <= common::kPi,
        "frontend.loop.max_heading_difference_deg", common::RadToDeg(loop.max_heading_difference),
        "must be in (0, 180]");
  Check(threads >= 0 && threads <= 4, "frontend.threads", threads,
        "must be in [0, 4] (0: one per core)");
  Check(std::isfinite(initial_heading), "input.initial_heading_deg",
        common::RadToDeg(initial_heading), "must be finite");
  Check(std::isfinite(start.north_m), "input.initial_pose.north_m", start.north_m, "must be finite");
  Check(std::isfinite(start.east_m), "input.initial_pose.east_m", start.east_m, "must be finite");
  Check(std::isfinite(start.north_std_m) && start.north_std_m >= 0.0,
        "input.initial_pose.north_std_m", start.north_std_m, "must be >= 0");
  Check(std::isfinite(start.east_std_m) && start.east_std_m >= 0.0,
        "input.initial_pose.east_std_m", start.east_std_m, "must be >= 0");
  Check(std::isfinite(start.heading_std) && start.heading_std >= 0.0 &&
            start.heading_std < common::kPi,
        "input.initial_pose.heading_std_deg", common::RadToDeg(start.heading_std),
        "must be in [0, 180)");
}

}  // namespace wheelslam::frontend
