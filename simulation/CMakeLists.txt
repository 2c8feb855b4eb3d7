# wheelslam::simulation: the scenario simulator behind `wheelslam simulate` (road network, lap
# plan, terrain, Wheel-INS error model). Knows nothing about YAML: apps/simulation_options.cc
# maps scenario files to simulation::Scenario.
add_library(wheelslam_simulation
  imu_synthesis.cc
  drives.cc
  kml_route.cc
  random_field.cc
  road_geometry.cc
  route.cc
  scenario.cc
  scenario_paths.cc
  simulator.cc
  speed_profile.cc
  terrain.cc
)
add_library(wheelslam::simulation ALIAS wheelslam_simulation)
target_include_directories(wheelslam_simulation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wheelslam_simulation PUBLIC wheelslam::common Eigen3::Eigen)
# Scenario names resolve in this source tree too (besides <exe>/../config/scenarios and ./config).
set_source_files_properties(scenario_paths.cc PROPERTIES
  COMPILE_DEFINITIONS WHEELSLAM_SIMULATION_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
