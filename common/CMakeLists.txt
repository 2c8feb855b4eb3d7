add_library(wheelslam_common
  butterworth.cc
  config.cc
  dr_io.cc
  geo_export.cc
  geodetic.cc
  error.cc
  huge_pages.cc
  memory.cc
  output_set.cc
  paths.cc
  trajectory_io.cc
  yaml_reader.cc
)
add_library(wheelslam::common ALIAS wheelslam_common)
target_include_directories(wheelslam_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wheelslam_common PUBLIC Eigen3::Eigen yaml-cpp)
# Also linked into the solver module (backend/CMakeLists.txt).
set_target_properties(wheelslam_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
