# wheelslam_backend: the Ceres SE(2) pose graph, g2o IO, closure-to-constraint model and the
# run-time Smoother. Depends on common/ only (never on frontend/).
add_library(wheelslam_backend
  false_loops.cc
  g2o_io.cc
  loop_constraints.cc
  odometry.cc
  pose_graph.cc
  relative_pose_cost.cc
  robust_loss.cc
  se2_covariance.cc
  smoother.cc
  smoother_io.cc
  trajectory_metrics.cc
)
add_library(wheelslam::backend ALIAS wheelslam_backend)
target_include_directories(wheelslam_backend PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wheelslam_backend PUBLIC wheelslam::common Ceres::ceres Eigen3::Eigen)
