# Back-end benchmarks (Google Benchmark): standard 2D pose graphs with and without random false
# loops, and the Smoother on Seq. 1. Run: build/tests/benchmarks/backend/backend_benchmark
# Shared data: the tests' WHEELSLAM_SHARED_DATA when set, else ../shared/data.
if(NOT DEFINED WHEELSLAM_SHARED_DATA)
  set(WHEELSLAM_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data")
endif()
add_executable(backend_benchmark posegraph_benchmark.cc smoother_benchmark.cc)
target_link_libraries(backend_benchmark PRIVATE wheelslam::backend benchmark::benchmark
                      benchmark::benchmark_main)
target_compile_definitions(backend_benchmark PRIVATE
  WHEELSLAM_SHARED_DATA="${WHEELSLAM_SHARED_DATA}")

# The front-end and the Smoother together, as `wheelslam run` drives them (only where the
# front-end is built; backend/ itself does not depend on it).
# Run: build/tests/benchmarks/backend/pipeline_benchmark
if(TARGET wheelslam_frontend)
  add_executable(pipeline_benchmark smoother_frontend_benchmark.cc)
  target_link_libraries(pipeline_benchmark PRIVATE wheelslam::backend wheelslam::frontend
                        benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(pipeline_benchmark PRIVATE
    WHEELSLAM_SHARED_DATA="${WHEELSLAM_SHARED_DATA}")
endif()
