// Wheel-INS config keys (section `ins:`) to ins::InsOptions: every key of the inertial navigator
// is read here and only here, with its unit converted once to SI (config/ins/*.yaml document the
// keys and their defaults).
#pragma once

#include "common/config.h"
#include "common/option_table.h"
#include "ins/ins_options.h"

namespace wheelslam::apps {

/// The table of the `ins.` keys (common/option_table.h): the reader, the range checks and
/// ins/README.md's key table come from it.
const common::OptionTable<ins::InsOptions>& InsKeys();

/// Reads every `ins.` key (recording each, for CheckAllKeysUsed and the effective config) and
/// validates the result. Throws ConfigError naming the file and the key.
ins::InsOptions ReadInsOptions(common::Config* config);

/// "+z", "-x", "y" to a unit vector; throws ConfigError naming `key` otherwise.
Eigen::Vector3d ParseAxis(const common::Config& config, const std::string& key,
                          const std::string& text);

}  // namespace wheelslam::apps
