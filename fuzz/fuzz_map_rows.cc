// libFuzzer target: the prior map's reader (map_rows.csv of a run folder, `run --prior-map`).
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "common/error.h"
#include "pipeline/prior_map_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace wheelslam;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const pipeline::MapDrive map = pipeline::ReadMapRows(in, "fuzz/map_rows.csv");
    // What the reader promises: rows and poses alike, finite, in time order.
    if (map.rows.size() != map.poses.size() || map.rows.size() < 2) __builtin_trap();
    for (size_t i = 0; i < map.rows.size(); ++i) {
      const common::DrRow& r = map.rows[i];
      if (!std::isfinite(r.time) || !(r.distance >= 0.0) || !(std::abs(r.roll) < 1.5708) ||
          !std::isfinite(map.poses[i].north) || (i > 0 && r.time < map.rows[i - 1].time)) {
        __builtin_trap();
      }
    }
  } catch (const common::DataError&) {
  }
  return 0;
}
