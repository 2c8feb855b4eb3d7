// The real Seq. 1 inputs for back-end tests and benchmarks: the DR file and the closures the
// reference filter accepted with one zero-noise particle (reference_events_default.csv).
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/dr_io.h"
#include "common/loop_closure.h"

namespace wheelslam::backend::testing {

inline std::string Seq1Dir() { return std::string(WHEELSLAM_SHARED_DATA) + "/wheelslam-seq1"; }

inline bool Seq1Available() {
  return std::ifstream(Seq1Dir() + "/wheel-ins_DR.bin").good() &&
         std::ifstream(Seq1Dir() + "/reference_events_default.csv").good();
}

/// Accepted closures (accepted == 1) of reference_events_default.csv, ordered by row.
inline std::vector<common::LoopClosure> ReadReferenceClosures(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // row,particle,revisit_row,corr,window_fill,n_above,accepted,weight
  std::vector<common::LoopClosure> out;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string f[8];
    for (auto& x : f) std::getline(s, x, ',');
    if (std::stoi(f[6]) != 1) continue;
    common::LoopClosure c;
    c.row = std::stoi(f[0]);
    c.matched_row = std::stoi(f[2]);
    c.correlation = std::stod(f[3]);
    c.n_above = std::stoi(f[5]);
    out.push_back(c);
  }
  return out;
}

}  // namespace wheelslam::backend::testing
