// Reads the back-end's options from the `backend.*` keys of the config (units converted once,
// here: *_deg keys become radians).
#pragma once

#include "backend/smoother.h"
#include "common/config.h"

namespace wheelslam::apps {

/// Reads every backend.* key (absent keys keep BackendOptions' defaults) and validates.
/// Throws common::ConfigError naming the key.
backend::BackendOptions ReadBackendOptions(common::Config& config);

}  // namespace wheelslam::apps
