// The Butterworth low-pass lives in common/ (ins/ needs it too); these names keep the simulator's
// spelling.
#pragma once

#include "common/butterworth.h"

namespace wheelslam::simulation {

using common::Biquad;
using common::ButterworthLowPass;
using common::SosFilter;
using common::SosFilterInitialState;
using common::SosFiltFilt;

}  // namespace wheelslam::simulation
