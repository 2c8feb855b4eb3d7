add_library(wheelslam_frontend
  draw_source.cc
  frontend_options.cc
  particle_filter.cc
  terrain_map.cc
  worker_pool.cc
)
add_library(wheelslam::frontend ALIAS wheelslam_frontend)
find_package(Threads REQUIRED)
target_link_libraries(wheelslam_frontend PUBLIC wheelslam::common PRIVATE Threads::Threads)
