wheelslam_add_test(apps_test SOURCES cli_test.cc LIBS wheelslam::common)
