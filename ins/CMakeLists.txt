# wheelslam::ins: Wheel-INS, the wheel-mounted inertial navigator (paper Sec. III-A): raw IMU
# readers, static alignment, strapdown mechanization with coning and sculling, the 21-state
# error-state EKF with wheel-speed and non-holonomic updates, and the resampling to DR rows.
# Depends on common/ only; knows nothing about YAML (apps/ins_options.cc maps the config).
add_library(wheelslam_ins
  csv_fields.cc
  dr_resampler.cc
  heading_source.cc
  imu_reader.cc
  ins_options.cc
  nav_io.cc
  nav_reader.cc
  strapdown.cc
  wheel_ins.cc
  wheel_velocity_measurement.cc
)
add_library(wheelslam::ins ALIAS wheelslam_ins)
target_include_directories(wheelslam_ins PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wheelslam_ins PUBLIC wheelslam::common Eigen3::Eigen)
