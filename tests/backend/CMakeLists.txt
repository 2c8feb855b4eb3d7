# Back-end tests: residuals and manifold, pose graph, g2o IO, closure model, Smoother, options,
# the posegraph CLI and the Seq. 1 lap-consistency check (skipped without the shared data).
wheelslam_add_test(backend_residual_test SOURCES residual_test.cc
                   LIBS wheelslam::backend GTest::gmock)
wheelslam_add_test(backend_test
  SOURCES pose_graph_test.cc g2o_io_test.cc smoother_test.cc loop_constraints_test.cc
          backend_options_test.cc
          posegraph_cli_test.cc seq1_smoother_test.cc revisit_model_test.cc
          odometry_calibration_test.cc
  LIBS wheelslam::backend wheelslam::pipeline)
