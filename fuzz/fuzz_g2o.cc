// libFuzzer target: the g2o reader (VERTEX_SE2, EDGE_SE2, FIX) behind `wheelslam posegraph`.
#include <cstdint>
#include <sstream>
#include <string>

#include "backend/g2o_io.h"
#include "common/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace wheelslam;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const backend::G2oGraph graph = backend::ReadG2o(in, "fuzz.g2o");
    for (const auto& e : graph.edges) {
      if (e.from < 0 || e.to < 0 || e.from >= static_cast<int>(graph.ids.size()) ||
          e.to >= static_cast<int>(graph.ids.size())) {
        __builtin_trap();
      }
    }
  } catch (const common::DataError&) {
  }
  return 0;
}
