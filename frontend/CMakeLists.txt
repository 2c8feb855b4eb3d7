add_library(wheelslam_frontend
  draw_source.cc
  frontend_options.cc
  particle_filter.cc
  terrain_map.cc
)
add_library(wheelslam::frontend ALIAS wheelslam_frontend)
target_link_libraries(wheelslam_frontend PUBLIC wheelslam::common)
