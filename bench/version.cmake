# Writes the version source of bench and benchd (bench/version.cpp.in) with the source commit.
# Run at every build (bench/CMakeLists.txt), it rewrites the file only when the commit or the
# tree's dirty state changes, so a build after a new commit relinks the two programs and
# nothing else, without a reconfigure.
#   cmake -DSOURCE_DIR=... -DGIT_EXECUTABLE=... -DPROJECT_VERSION=... -DTEMPLATE=... -DOUTPUT=...
#         -P bench/version.cmake
set(BENCH_PROJECT_VERSION "${PROJECT_VERSION}")
set(BENCH_SOURCE_COMMIT unknown)
if(GIT_EXECUTABLE)
  # Only the source tree's own repository: a tree unpacked inside another one is not a git tree.
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" rev-parse --show-toplevel
                  OUTPUT_VARIABLE top RESULT_VARIABLE top_status ERROR_QUIET
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(top_status EQUAL 0)
    file(REAL_PATH "${top}" top)
    file(REAL_PATH "${SOURCE_DIR}" source)
  endif()
  if(top_status EQUAL 0 AND top STREQUAL source)
    # The commit's hash (no tag names: --exclude=*), "-dirty" with uncommitted changes.
    execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" describe --always --dirty
                            --abbrev=12 --exclude=*
                    OUTPUT_VARIABLE commit RESULT_VARIABLE commit_status ERROR_QUIET
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(commit_status EQUAL 0 AND NOT commit STREQUAL "")
      set(BENCH_SOURCE_COMMIT "${commit}")
    endif()
  endif()
endif()
configure_file("${TEMPLATE}" "${OUTPUT}" @ONLY)
