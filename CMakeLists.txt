# wheelslam: Wheel-SLAM front-end (Wu et al., RA-L 2022) with a Ceres pose-graph back-end.
cmake_minimum_required(VERSION 3.16)
project(wheelslam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# The top-level project, or a part of another one (add_subdirectory(wheelslam)): then the tests and
# benchmarks are off by default, the parent's build type is left alone, and the imported targets of
# the dependencies are global, so that the parent's targets can link wheelslam::* (whose
# interfaces name Ceres::ceres, Eigen3::Eigen, yaml-cpp) without finding them again.
if("${CMAKE_SOURCE_DIR}" STREQUAL "${PROJECT_SOURCE_DIR}")
  set(WHEELSLAM_TOP_LEVEL ON)
else()
  set(WHEELSLAM_TOP_LEVEL OFF)
  set(CMAKE_FIND_PACKAGE_TARGETS_GLOBAL ON)  # CMake >= 3.24
endif()
if(WHEELSLAM_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
if("${PROJECT_SOURCE_DIR}" STREQUAL "${PROJECT_BINARY_DIR}")
  message(FATAL_ERROR "Build out of the source tree, e.g. cmake -S . -B build")
endif()

option(WHEELSLAM_BUILD_TESTS "Build the GoogleTest suite" ${WHEELSLAM_TOP_LEVEL})
option(WHEELSLAM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${WHEELSLAM_TOP_LEVEL})
option(WHEELSLAM_BUILD_PYTHON "Build the Python module (python/) when pybind11 is found" ON)
option(WHEELSLAM_INSTALL "Install rules (libraries, headers, CMake package, wheelslam.pc, program)"
       ${WHEELSLAM_TOP_LEVEL})
option(WHEELSLAM_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang)" OFF)

# Same bytes on every platform: no fused multiply-add contraction behind our back.
add_compile_options(-Wall -Wextra -ffp-contract=off)
# x86-64-v2 (SSE4.2, every x86-64 processor since 2009): ceil and nearbyint in the filter's inner
# loop become single instructions (10 % of the front-end's time); results are bit-identical.
set(WHEELSLAM_MARCH "x86-64-v2" CACHE STRING "-march= for x86-64 builds (empty: compiler default)")
if(WHEELSLAM_MARCH AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag("-march=${WHEELSLAM_MARCH}" WHEELSLAM_HAS_MARCH)
  if(WHEELSLAM_HAS_MARCH)
    add_compile_options(-march=${WHEELSLAM_MARCH})
  endif()
endif()

# Sanitizers for the CI's second build (scripts/test.sh): e.g. -DWHEELSLAM_SANITIZE=address,undefined.
set(WHEELSLAM_SANITIZE "" CACHE STRING "-fsanitize= list (empty: none)")
if(WHEELSLAM_SANITIZE)
  add_compile_options(-fsanitize=${WHEELSLAM_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${WHEELSLAM_SANITIZE})
  # Eigen treats glibc's malloc as 16-byte aligned except under ASan (__SANITIZE_ADDRESS__), and
  # then frees with its own offset scheme: matrices that Debian's (uninstrumented) Ceres
  # allocates would be freed wrongly by our code. Keep Ceres' view.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Ceres REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
include(GNUInstallDirs)

add_subdirectory(common)
foreach(module frontend backend simulation ins pipeline python apps)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(WHEELSLAM_INSTALL)
  include(cmake/install.cmake)
endif()

if(WHEELSLAM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(WHEELSLAM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  if(EXISTS ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt)
    add_subdirectory(tests)
  endif()
endif()
if(WHEELSLAM_BUILD_BENCHMARKS AND EXISTS ${PROJECT_SOURCE_DIR}/tests/benchmarks/CMakeLists.txt)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/benchmarks)
endif()
