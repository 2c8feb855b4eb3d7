# Back-end benchmarks (Google Benchmark): standard 2D pose graphs with and without random false
# loops, and the Smoother on Seq. 1. Run: build/tests/benchmarks/backend/backend_benchmark
add_executable(backend_benchmark posegraph_benchmark.cc smoother_benchmark.cc)
target_link_libraries(backend_benchmark PRIVATE wheelslam::backend benchmark::benchmark
                      benchmark::benchmark_main)
target_compile_definitions(backend_benchmark PRIVATE
  WHEELSLAM_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
