# Tests mirror the modules: tests/<module>/CMakeLists.txt, each using wheelslam_add_test().
# Tests find shared data at ../shared/data from the project root and skip when it is absent.
set(WHEELSLAM_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "shared data folder")
set(WHEELSLAM_EXE "$<TARGET_FILE:wheelslam>")

function(wheelslam_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    WHEELSLAM_SHARED_DATA="${WHEELSLAM_SHARED_DATA}"
    WHEELSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WHEELSLAM_EXE_PATH="$<TARGET_FILE:wheelslam>")
  add_dependencies(${name} wheelslam)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(module common frontend backend simulation ins pipeline apps evaluation install python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
