# wheelslam::pipeline: the run as a library (pipeline.h): options from the YAML config
# (pipeline_options.h; YAML is read here, never in frontend/ or backend/), rows in, the
# front-end and the back-end wired, results and their output files out. Depends on common/,
# frontend/ and the Ceres-free back-end (the solver is the module libwheelslam_solver.so).
add_library(wheelslam_pipeline
  backend_config.cc
  frontend_config.cc
  map_history.cc
  pipeline.cc
  prior_map_io.cc
  run_outputs.cc
)
add_library(wheelslam::pipeline ALIAS wheelslam_pipeline)
target_link_libraries(wheelslam_pipeline PUBLIC wheelslam::common wheelslam::frontend
                      wheelslam::backend_core)
set_target_properties(wheelslam_pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)
