# The evaluation suite (Python, evaluation/*.py) tested with unittest under Debian's python3
# (the one with numpy, scipy and matplotlib). Each test module is one ctest entry; unittest -v
# prints every test and "Ran N tests", and exits non-zero on any failure or error.
set(WHEELSLAM_PYTHON3 "/usr/bin/python3" CACHE FILEPATH
    "Python 3 with numpy, scipy and matplotlib for the evaluation tests")

set(_evaluation_env
    "PYTHONDONTWRITEBYTECODE=1"
    "MPLBACKEND=Agg"
    "WHEELSLAM_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "WHEELSLAM_SHARED_DATA=${WHEELSLAM_SHARED_DATA}")
if(TARGET wheelslam)
  list(APPEND _evaluation_env "WHEELSLAM_EXE=$<TARGET_FILE:wheelslam>")
endif()

# name -> unittest target (a module, or module.Class)
set(_evaluation_tests
    metrics test_metrics
    oracle test_oracle
    lanes test_lanes
    odometry_check test_odometry_check
    dr_quality_sweep test_dr_quality_sweep
    io_and_cli test_io_and_cli
    hostile_inputs test_hostile_inputs
    hostile_campaign test_hostile_campaign
    lap_consistency test_lap_consistency
    prior_map test_prior_map
    montecarlo test_montecarlo
    demo_script test_pipeline.DemoScriptTest
    real_data test_real_data
    pipeline test_pipeline.RealPipelineTest
    wid test_wid
    evo_ape test_evo_ape
    geo test_geo
    function_lengths test_function_lengths
    scenario_table test_scenario_table
    plots test_plots
    drives test_drives)
list(LENGTH _evaluation_tests _count)
math(EXPR _last "${_count} - 1")
foreach(_i RANGE 0 ${_last} 2)
  math(EXPR _j "${_i} + 1")
  list(GET _evaluation_tests ${_i} module)
  list(GET _evaluation_tests ${_j} target)
  add_test(NAME evaluation_${module}
           COMMAND ${WHEELSLAM_PYTHON3} -m unittest -v ${target}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(evaluation_${module} PROPERTIES
                       ENVIRONMENT "${_evaluation_env}"
                       LABELS "evaluation;python"
                       TIMEOUT 300)
endforeach()
# Shared data or a real executable with `simulate` and `run` may be absent: ctest then shows
# these two as skipped (with unittest's reason in the output).
set_tests_properties(evaluation_real_data PROPERTIES SKIP_REGULAR_EXPRESSION "skipped=[1-9]")
set_tests_properties(evaluation_pipeline PROPERTIES SKIP_REGULAR_EXPRESSION "skipped=[1-9]")
set_tests_properties(evaluation_wid PROPERTIES SKIP_REGULAR_EXPRESSION "skipped=[1-9]")
set_tests_properties(evaluation_geo PROPERTIES SKIP_REGULAR_EXPRESSION "skipped=[1-9]")
set_tests_properties(evaluation_drives PROPERTIES SKIP_REGULAR_EXPRESSION "skipped=[1-9]")
