# The installed tree used by an external project (consumer_test.sh; tests/consumer is that
# project): find_package, pkg-config and add_subdirectory; trajectories byte-identical to
# `wheelslam run` on a simulated drive, and on Seq. 1 where ../shared/data has it.
if(WHEELSLAM_INSTALL)
  add_test(NAME install_consumer_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${PROJECT_BINARY_DIR}
            ${PROJECT_SOURCE_DIR} ${WHEELSLAM_SHARED_DATA} "${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties(install_consumer_test PROPERTIES TIMEOUT 300
    ENVIRONMENT "CXX=${CMAKE_CXX_COMPILER}")
endif()
