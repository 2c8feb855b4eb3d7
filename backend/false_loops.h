// Random false loop closures for robustness experiments, as the Vertigo suite's
// generateDataset.py makes them (Suenderhauf and Protzel, IROS 2012): two poses drawn uniformly
// (not neighbours), measurement x, y ~ N(0, 0.3 m), theta ~ N(0, 10 deg), with the information
// of the graph's first loop edge. Seeded with common::Rng: same seed, same edges, any platform.
#pragma once

#include <cstdint>

#include "backend/g2o_io.h"

namespace wheelslam::backend {

/// Appends `count` false loops to `graph`; returns how many were added. Needs >= 3 nodes.
int AddRandomFalseLoops(G2oGraph* graph, int count, uint64_t seed);

}  // namespace wheelslam::backend
