wheelslam_add_test(apps_test SOURCES cli_test.cc LIBS wheelslam::common)
target_include_directories(apps_test PRIVATE ${PROJECT_SOURCE_DIR})
wheelslam_add_test(apps_hardening_test SOURCES hardening_test.cc LIBS wheelslam::common)
target_include_directories(apps_hardening_test PRIVATE ${PROJECT_SOURCE_DIR})
wheelslam_add_test(apps_provenance_test SOURCES provenance_test.cc
                   LIBS wheelslam::common nlohmann_json::nlohmann_json)
target_include_directories(apps_provenance_test PRIVATE ${PROJECT_SOURCE_DIR})
