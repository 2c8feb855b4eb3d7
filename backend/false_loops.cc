#include "backend/false_loops.h"

#include <algorithm>

#include "common/angles.h"
#include "common/random.h"

namespace wheelslam::backend {

int AddRandomFalseLoops(G2oGraph* graph, int count, uint64_t seed) {
  const int n = static_cast<int>(graph->ids.size());
  if (n < 3 || count <= 0) return 0;
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity() * 42.0;  // Vertigo's fallback
  for (const auto& e : graph->edges) {
    if (e.is_loop) {
      information = e.information;
      break;
    }
  }
  common::Rng rng(common::HashCombine(seed, 0xfa15e100ULL));
  const auto draw_node = [&rng, n] { return std::min(n - 1, static_cast<int>(rng.Uniform() * n)); };
  for (int k = 0; k < count; ++k) {
    int a = 0, b = 0;
    while (std::abs(a - b) < 2) {
      a = draw_node();
      b = draw_node();
    }
    if (a > b) std::swap(a, b);
    common::RelativePoseConstraint c;
    c.from = a;
    c.to = b;
    c.measurement = {0.3 * rng.Normal(), 0.3 * rng.Normal(), common::DegToRad(10.0) * rng.Normal()};
    c.information = information;
    c.is_loop = true;
    graph->edges.push_back(c);
  }
  return count;
}

}  // namespace wheelslam::backend
