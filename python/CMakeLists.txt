# The Python module `wheelslam` (pybind11; Debian's pybind11-dev and python3-dev): built into
# build/python/ when pybind11 is found, installed into WHEELSLAM_PYTHON_INSTALL_DIR. It links the
# pipeline statically and loads the solver module like the program does, through its RUNPATH
# (the build folder; installed: the library folder).
if(NOT WHEELSLAM_BUILD_PYTHON)
  return()
endif()
if(WHEELSLAM_SANITIZE)
  # An instrumented extension needs the sanitizer runtime preloaded into the interpreter.
  message(STATUS "wheelslam: the Python module is not built with WHEELSLAM_SANITIZE")
  return()
endif()
# Debian's interpreter, where python3-numpy is (the evaluation scripts' /usr/bin/python3), unless
# -DPython3_EXECUTABLE says otherwise: a pyenv or venv python3 first in PATH has no numpy.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python of the module")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_FOUND)
  message(STATUS "wheelslam: pybind11 or the Python headers not found: no Python module "
                 "(apt-get install pybind11-dev python3-dev)")
  return()
endif()
pybind11_add_module(wheelslam_python MODULE wheelslam_module.cc)
target_link_libraries(wheelslam_python PRIVATE wheelslam::pipeline)
set(WHEELSLAM_PYTHON_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages"
    CACHE STRING "where `cmake --install` puts the Python module (relative to the prefix)")
file(RELATIVE_PATH wheelslam_python_to_lib /prefix/${WHEELSLAM_PYTHON_INSTALL_DIR}
     /prefix/${CMAKE_INSTALL_LIBDIR})
set_target_properties(wheelslam_python PROPERTIES
  OUTPUT_NAME wheelslam
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
  BUILD_RPATH ${PROJECT_BINARY_DIR}
  INSTALL_RPATH "$ORIGIN/${wheelslam_python_to_lib}")
add_dependencies(wheelslam_python wheelslam_solver)
if(WHEELSLAM_INSTALL)
  install(TARGETS wheelslam_python LIBRARY DESTINATION ${WHEELSLAM_PYTHON_INSTALL_DIR})
endif()
set(WHEELSLAM_PYTHON_MODULE_DIR ${PROJECT_BINARY_DIR}/python PARENT_SCOPE)
