# Google Benchmark programs (speed and memory targets are measured here, never in tests).
foreach(module frontend backend simulation)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
