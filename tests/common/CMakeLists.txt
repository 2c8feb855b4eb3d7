wheelslam_add_test(common_test SOURCES config_test.cc dr_io_test.cc geodetic_test.cc pose2_test.cc
  option_table_test.cc random_test.cc sha256_test.cc trajectory_io_test.cc yaml_reader_test.cc LIBS wheelslam::common)
