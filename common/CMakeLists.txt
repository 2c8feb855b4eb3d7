add_library(wheelslam_common
  butterworth.cc
  config.cc
  option_table.cc
  dr_io.cc
  geo_export.cc
  geo_options.cc
  geodetic.cc
  error.cc
  huge_pages.cc
  memory.cc
  output_set.cc
  paths.cc
  sha256.cc
  trajectory_io.cc
  yaml_reader.cc
)
add_library(wheelslam::common ALIAS wheelslam_common)
# Built: the source tree (#include "common/config.h"); installed: include/wheelslam (the same
# includes) and include/ (#include <wheelslam/common/config.h>).
target_include_directories(wheelslam_common PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/wheelslam>
                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(wheelslam_common PUBLIC Eigen3::Eigen yaml-cpp)
# Also linked into the solver module (backend/CMakeLists.txt).
set_target_properties(wheelslam_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(WHEELSLAM_SANITIZE)
  # The installed archives are instrumented: programs linking them need the sanitizers' runtime.
  target_link_options(wheelslam_common INTERFACE
                      $<INSTALL_INTERFACE:-fsanitize=${WHEELSLAM_SANITIZE}>)
endif()
