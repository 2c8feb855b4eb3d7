# Google Benchmark programs (speed and memory targets are measured here, never in tests) and
# measurement programs of the READMEs (ins: the filter's NEES study).
foreach(module frontend backend simulation ins)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
