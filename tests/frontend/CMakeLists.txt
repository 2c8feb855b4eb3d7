wheelslam_add_test(frontend_test SOURCES particle_filter_test.cc prior_map_test.cc terrain_map_test.cc
                   LIBS wheelslam::frontend)
target_include_directories(frontend_test PRIVATE ${PROJECT_SOURCE_DIR})
