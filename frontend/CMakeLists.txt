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
# Position-independent for the Python module (python/), which links it into a shared object;
# no semantic interposition, so that the filter's own functions still inline as in an executable.
set_target_properties(wheelslam_frontend PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(wheelslam_frontend PRIVATE -fno-semantic-interposition)
