# End-to-end tests of the `bench` command-line tool: they run the built executable.
bench_test(bench_cli_tests
  SOURCES cli_test.cpp report_store_test.cpp
  LIBS nlohmann_json::nlohmann_json SQLite::SQLite3)
# The tests spawn this exact binary, so it must be built first and its path compiled in.
target_compile_definitions(bench_cli_tests PRIVATE "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\""
                                                   "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
                                                   BENCH_PROJECT_VERSION="${PROJECT_VERSION}"
                                                   BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_cli_tests bench benchd)

# benchd as a process, against bench devsim as a process and against its in-process simulation;
# its API server in the test's process. That one is left out of the sanitizer build: GCC's UBSan
# vptr check, run in this test program, rejects the objects that Debian's shared spdlog and fmt
# libraries make ("invalid vptr" in fmt's buffer and spdlog's logger), while benchd itself, built
# the same way, passes its tests under it.
set(benchd_sources daemon_test.cpp daemon_store_test.cpp text_input_test.cpp)
if(NOT BENCH_SANITIZE)
  list(APPEND benchd_sources api_server_test.cpp)
endif()
bench_test(benchd_tests
  SOURCES ${benchd_sources}
  LIBS bench_daemon bench::cli bench::procedures PkgConfig::MODBUS SQLite::SQLite3
  LABELS daemon
  DEFINES "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"" "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
          BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(benchd_tests bench benchd)

# The soak (docs/daemon.md): built in the release preset only, never run by ctest; run the
# program itself.
if(BENCH_SANITIZE)
  return()
endif()
add_executable(benchd_soak_tests soak_test.cpp)
target_link_libraries(benchd_soak_tests PRIVATE bench::cli GTest::gtest GTest::gmock
                                                GTest::gtest_main PkgConfig::MODBUS bench_options)
target_include_directories(benchd_soak_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(benchd_soak_tests PRIVATE "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\""
                           "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
                           BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(benchd_soak_tests bench benchd)
