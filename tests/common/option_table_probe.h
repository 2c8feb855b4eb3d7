// Helpers for the option tables' tests. A module's Validate() (the guard for options built in
// code) and its option table (the check of a config) must agree: for every row with a numeric
// range, a value just outside each bound is rejected by Validate naming the row's key.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/error.h"
#include "common/option_table.h"

namespace wheelslam::testing {

/// The value a config's effective values hold at a dotted key, as YAML text ("" when absent).
inline std::string EffectiveAt(const common::Config& config, const std::string& key) {
  std::vector<YAML::Node> path{config.Effective()};
  for (const std::string& part : common::SplitKey(key)) {
    const YAML::Node& current = path.back();
    if (!current.IsMap() || !current[part]) return "";
    path.push_back(current[part]);
  }
  YAML::Emitter out;
  out << path.back();
  return out.c_str();
}

/// The message of the common::ConfigError `read` throws, or "no error".
inline std::string ConfigErrorOf(const std::function<void()>& read) {
  try {
    read();
  } catch (const common::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

template <class Options>
void ExpectValidateRejectsOutsideEveryRange(const common::OptionTable<Options>& table,
                                            const Options& valid,
                                            const std::function<void(const Options&)>& validate,
                                            const std::string& prefix,
                                            const std::set<std::string>& skip = {}) {
  ASSERT_NO_THROW(validate(valid));
  int probed = 0;
  for (const common::OptionRow<Options>& row : table.rows()) {
    const common::Range& r = row.numeric_range;
    if (!row.set_typed || r.spec().empty() || r.by_hand() || skip.count(row.path) > 0 ||
        row.path.rfind(prefix, 0) != 0) {
      continue;
    }
    const double step = row.integer ? 1.0 : 1e-6;
    for (const bool low : {true, false}) {
      const double bound = low ? r.lo() : r.hi();
      if (!std::isfinite(bound)) continue;
      const bool open = low ? r.lo_open() : r.hi_open();
      const double outside =
          open ? bound : bound + (low ? -1.0 : 1.0) * step * std::max(1.0, std::abs(bound));
      Options o = valid;
      row.set_typed(o, outside);
      try {
        validate(o);
        ADD_FAILURE() << row.path << " = " << outside
                      << " accepted by Validate, table: " << r.spec();
      } catch (const common::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find(row.path), std::string::npos)
            << row.path << " = " << outside << ": " << e.what();
      }
      ++probed;
    }
  }
  EXPECT_GT(probed, 0);
}

}  // namespace wheelslam::testing
