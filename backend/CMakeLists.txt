# The back-end in two libraries, so that the `wheelslam` program starts without Ceres:
#   wheelslam_backend_core  options, g2o IO, closure-to-constraint model, metrics, CSV output and
#                           the solver-module loader; no Ceres symbols (only its headers);
#   wheelslam_backend       the Ceres SE(2) pose graph and the run-time Smoother (tests and
#                           benchmarks link it directly);
# and the solver module libwheelslam_solver.so (wheelslam_backend behind one table, loaded at
# run time by the program; solver_module.h). Depends on common/ only (never on frontend/).
add_library(wheelslam_backend_core STATIC
  false_loops.cc
  g2o_io.cc
  linear_initialization.cc
  loop_constraints.cc
  revisit_model.cc
  odometry.cc
  odometry_calibration.cc
  options.cc
  pass_pairs.cc
  se2_covariance.cc
  smoother_io.cc
  solver_loader.cc
  trajectory_metrics.cc
)
add_library(wheelslam::backend_core ALIAS wheelslam_backend_core)
target_include_directories(wheelslam_backend_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_include_directories(wheelslam_backend_core SYSTEM PUBLIC
                           $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(wheelslam_backend_core PUBLIC wheelslam::common Eigen3::Eigen ${CMAKE_DL_LIBS})
set_target_properties(wheelslam_backend_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(wheelslam_backend STATIC
  g2o_solve.cc
  graph_stage.cc
  lane_stage.cc
  loop_factors.cc
  pose_graph.cc
  relative_pose_cost.cc
  robust_loss.cc
  smoother.cc
  solve_window.cc
)
add_library(wheelslam::backend ALIAS wheelslam_backend)
target_link_libraries(wheelslam_backend PUBLIC wheelslam::backend_core Ceres::ceres)
set_target_properties(wheelslam_backend PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(wheelslam_solver MODULE solver_module.cc)
target_link_libraries(wheelslam_solver PRIVATE wheelslam::backend)
# Only the entry point is exported; the module's copies of common/ and of the back-end stay its own.
set_target_properties(wheelslam_solver PROPERTIES
  OUTPUT_NAME wheelslam_solver
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_link_options(wheelslam_solver PRIVATE -Wl,--exclude-libs,ALL)
