add_executable(frontend_benchmark frontend_benchmark.cc)
target_link_libraries(frontend_benchmark PRIVATE wheelslam::frontend benchmark::benchmark)
target_compile_definitions(frontend_benchmark PRIVATE
  WHEELSLAM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
