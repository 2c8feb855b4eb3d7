# libFuzzer targets (clang only): configure a separate build with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DWHEELSLAM_BUILD_FUZZERS=ON \
#     -DWHEELSLAM_SANITIZE=address,undefined,fuzzer-no-link -DWHEELSLAM_BUILD_TESTS=OFF \
#     -DWHEELSLAM_BUILD_BENCHMARKS=OFF
# and build the target `fuzzers`; scripts/fuzz.sh does all of it and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WHEELSLAM_BUILD_FUZZERS needs clang (libFuzzer): CXX=clang++")
endif()
add_custom_target(fuzzers)
function(wheelslam_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(fuzzers ${name})
endfunction()

# The targets compile the few sources they exercise themselves (not the front-end, back-end and
# simulation libraries), which keeps the CI's fuzz build short.
set(src ${PROJECT_SOURCE_DIR})
wheelslam_add_fuzzer(fuzz_dr_binary SOURCES fuzz_dr_binary.cc LIBS wheelslam::common)
wheelslam_add_fuzzer(fuzz_dr_text SOURCES fuzz_dr_text.cc LIBS wheelslam::common)
wheelslam_add_fuzzer(fuzz_config
  SOURCES fuzz_config.cc ${src}/pipeline/frontend_config.cc ${src}/pipeline/backend_config.cc
          ${src}/frontend/frontend_options.cc ${src}/backend/options.cc
  LIBS wheelslam::common)
wheelslam_add_fuzzer(fuzz_scenario
  SOURCES fuzz_scenario.cc ${src}/apps/simulation_options.cc ${src}/simulation/scenario.cc
          ${src}/simulation/kml_route.cc
  LIBS wheelslam::common)
wheelslam_add_fuzzer(fuzz_imu_binary SOURCES fuzz_imu_binary.cc LIBS wheelslam::ins)
wheelslam_add_fuzzer(fuzz_imu_csv SOURCES fuzz_imu_csv.cc LIBS wheelslam::ins)
wheelslam_add_fuzzer(fuzz_nav SOURCES fuzz_nav.cc LIBS wheelslam::ins)
wheelslam_add_fuzzer(fuzz_g2o SOURCES fuzz_g2o.cc ${src}/backend/g2o_io.cc ${src}/backend/se2_covariance.cc
  LIBS wheelslam::common)
wheelslam_add_fuzzer(fuzz_map_rows SOURCES fuzz_map_rows.cc ${src}/pipeline/prior_map_io.cc
  LIBS wheelslam::common)
foreach(target fuzz_config fuzz_g2o)
  target_include_directories(${target} SYSTEM PRIVATE
                             $<TARGET_PROPERTY:Ceres::ceres,INTERFACE_INCLUDE_DIRECTORIES>)
endforeach()
