# Speed of `wheelslam simulate` per scenario (the library call, without file output).
add_executable(simulation_benchmark simulation_benchmark.cc ${PROJECT_SOURCE_DIR}/apps/simulation_options.cc)
target_link_libraries(simulation_benchmark PRIVATE wheelslam::simulation benchmark::benchmark)
target_compile_definitions(simulation_benchmark PRIVATE WHEELSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
