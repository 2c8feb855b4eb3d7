# Simulator tests: filter design against SciPy, geometry, terrain symmetry, determinism, ground
# truth consistency, roll statistics and DR drift against the real file's figures, every scenario
# file, and the CLI's error handling. apps/simulation_options.cc (the YAML mapping) is compiled in.
wheelslam_add_test(simulation_test
  SOURCES
    butterworth_test.cc
    dr_statistics.cc
    drives_test.cc
    geometry_test.cc
    scenario_files_test.cc
    simulate_cli_test.cc
    simulator_test.cc
    terrain_test.cc
    ${PROJECT_SOURCE_DIR}/apps/simulation_options.cc
  LIBS wheelslam::simulation)
