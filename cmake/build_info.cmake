# Writes build_info.cc (apps/build_info.h) at build time, so that the git commit is the one the
# program is built from, not the one CMake last configured; the file is rewritten only when its
# content changes (configure_file), so an unchanged tree recompiles nothing.
# cmake -DSOURCE_DIR= -DOUTPUT= -DTEMPLATE= -DVERSION= -DBUILD_TYPE= -DCOMPILER= -DCERES= -DEIGEN=
#       -DYAML_CPP= -DSUITESPARSE= -P build_info.cmake
set(WHEELSLAM_GIT_COMMIT "unknown")
set(WHEELSLAM_GIT_DIRTY "false")
find_program(GIT_EXECUTABLE git)
if(GIT_EXECUTABLE AND EXISTS "${SOURCE_DIR}/.git")
  execute_process(COMMAND ${GIT_EXECUTABLE} -C "${SOURCE_DIR}" rev-parse HEAD
                  OUTPUT_VARIABLE commit RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE
                  ERROR_QUIET)
  if(rc EQUAL 0)
    set(WHEELSLAM_GIT_COMMIT "${commit}")
    execute_process(COMMAND ${GIT_EXECUTABLE} -C "${SOURCE_DIR}" status --porcelain
                            --untracked-files=no
                    OUTPUT_VARIABLE changes RESULT_VARIABLE rc ERROR_QUIET)
    if(rc EQUAL 0 AND NOT changes STREQUAL "")
      set(WHEELSLAM_GIT_DIRTY "true")
    endif()
  endif()
endif()
configure_file("${TEMPLATE}" "${OUTPUT}" @ONLY)
