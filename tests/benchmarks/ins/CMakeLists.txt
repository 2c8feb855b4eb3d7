# A measurement program (not a test): the Wheel-INS filter's NEES by axis over many seeds
# (docs/experiments/ins-nees-consistency.md). The YAML mappings of apps/ are compiled in, as in ins_test.
add_executable(ins_nees_study ins_nees_study.cc
  ${PROJECT_SOURCE_DIR}/apps/imu_synthesis_options.cc
  ${PROJECT_SOURCE_DIR}/apps/ins_options.cc
  ${PROJECT_SOURCE_DIR}/apps/simulation_options.cc)
target_include_directories(ins_nees_study PRIVATE ${PROJECT_SOURCE_DIR}/tests/ins)
target_link_libraries(ins_nees_study PRIVATE wheelslam::ins wheelslam::simulation)
target_compile_definitions(ins_nees_study PRIVATE WHEELSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
