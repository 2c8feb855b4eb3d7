# The pipeline library: the files of `wheelslam run` from the API, streaming, options, bad input.
wheelslam_add_test(pipeline_test SOURCES pipeline_test.cc
                   LIBS wheelslam::pipeline wheelslam::backend nlohmann_json::nlohmann_json)
target_include_directories(pipeline_test PRIVATE ${PROJECT_SOURCE_DIR})
# The solver module is found through the RUNPATH (backend/solver_module.h), as an installed
# program's is.
set_target_properties(pipeline_test PROPERTIES BUILD_RPATH ${PROJECT_BINARY_DIR})
add_dependencies(pipeline_test wheelslam_solver)
# `run --export-graph` and `posegraph --summary` end to end.
wheelslam_add_test(export_graph_test SOURCES export_graph_test.cc
                   LIBS wheelslam::backend_core nlohmann_json::nlohmann_json)
target_include_directories(export_graph_test PRIVATE ${PROJECT_SOURCE_DIR})
