// The back-end's Ceres-dependent entry points behind one table, so that the `wheelslam` program
// starts without Ceres, SuiteSparse, BLAS and their ~20 shared libraries (several milliseconds
// for every run, including front-end-only ones) and loads them with the solver module
// (libwheelslam_solver.so, built beside the executable) when a run first needs the solver.
// Tests and benchmarks link wheelslam_backend directly and do not need it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "backend/g2o_io.h"
#include "backend/pose_graph.h"
#include "backend/smoother.h"

namespace wheelslam::backend {

/// A solved g2o graph.
struct G2oSolution {
  PoseGraphSummary summary;
  std::vector<common::Pose2> poses;
  std::vector<ConstraintResult> results;  ///< one per edge of the graph, in its order
};

/// Builds the pose graph of `graph` (its FIX lines choose the gauge, else the first node stays
/// fixed) and solves it.
G2oSolution SolveG2oGraph(const G2oGraph& graph, const PoseGraphOptions& options);

struct SolverModule {
  static constexpr int kAbiVersion = 7;  // 2: grows row by row; 3: SolveReport::num_free_nodes and
                                         // Update(row, closures, unchanged_prefix); 4: FinalGraph bias states;
                                         // 5: the batch check, linear initialization; 6: its costs;
                                         // 7: SetJointMap
  int abi_version = kAbiVersion;
  // The layouts both sides must agree on.
  size_t backend_options_size = sizeof(BackendOptions);
  size_t g2o_graph_size = sizeof(G2oGraph);
  std::unique_ptr<SmootherInterface> (*make_smoother)(const BackendOptions& options,
                                             const std::vector<common::DrRow>& rows, int num_rows,
                                             double initial_heading_rad, double distance_std_ratio,
                                             double heading_increment_std_rad) = nullptr;
  G2oSolution (*solve_g2o)(const G2oGraph& graph, const PoseGraphOptions& options) = nullptr;
};

/// The module's table, loaded on the first call from `module_path` (later calls return the
/// loaded table). Default: the file named by the environment variable WHEELSLAM_SOLVER_MODULE,
/// else kSolverModuleName beside the running executable, else kSolverModuleName through the
/// dynamic linker's search (the calling object's RUNPATH: the installed program's
/// $ORIGIN/../lib, the installed library folder for programs built with find_package(wheelslam),
/// the Python module's folder; LD_LIBRARY_PATH).
/// Throws std::runtime_error naming the file when it cannot be loaded or does not match this
/// build.
const SolverModule& LoadSolverModule(const std::string& module_path = "");

constexpr const char* kSolverModuleName = "libwheelslam_solver.so";

}  // namespace wheelslam::backend

/// The symbol the module exports.
extern "C" const wheelslam::backend::SolverModule* wheelslam_solver_module();
