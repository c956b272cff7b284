# End-to-end tests of the `bench` command-line tool: they run the built executable.
# Their campaign runs take up to a minute under ASan: they start first, beside the daemon's.
bench_test(bench_cli_tests
  SOURCES cli_test.cpp
  LIBS nlohmann_json::nlohmann_json SQLite::SQLite3
  PROPERTIES COST 1000)
# The tests spawn this exact binary, so it must be built first and its path compiled in.
target_compile_definitions(bench_cli_tests PRIVATE "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\""
                                                   "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
                                                   BENCH_PROJECT_VERSION="${PROJECT_VERSION}"
                                                   BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(bench_cli_tests bench benchd)

# A campaign run and six reports of its store through the real bench: 10 s in the release build,
# a minute and a half under ASan, which runs the same report code in the campaign tests
# (CampaignRun.ReportReadsTheMonitorLogAndTheRecordings) and the older store's in bench_cli_tests.
bench_test(report_store_tests
  SOURCES report_store_test.cpp
  LIBS nlohmann_json::nlohmann_json SQLite::SQLite3
  LABELS slow
  DEFINES "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"" BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET report_store_tests)  # not in the sanitizer build
  add_dependencies(report_store_tests bench)
endif()

# benchd as a process, against bench devsim as a process and against its in-process simulation.
bench_test(benchd_tests
  SOURCES daemon_test.cpp daemon_store_test.cpp text_input_test.cpp
  LIBS bench_daemon bench::cli bench::procedures PkgConfig::MODBUS SQLite::SQLite3
  LABELS daemon
  DEFINES "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"" "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
          BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(benchd_tests bench benchd)

# bench web against benchd as processes: access, hostile clients, a daemon that stops answering.
bench_test(web_console_tests
  SOURCES web_test.cpp
  LIBS bench::cli bench::procedures PkgConfig::MODBUS
  LABELS daemon
  DEFINES "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"" "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
          BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(web_console_tests bench benchd)

# benchd's API server in the test's process, with every file descriptor taken. UBSan's vptr check
# probes an object's memory through a pipe, and with no descriptor left it reports each object it
# checks as having an "invalid vptr": in the sanitizer build this program runs without that one
# check (api_server_ubsan_suppressions.txt), every other check on.
set(api_server_environment "")
if(BENCH_SANITIZE)
  set(api_server_environment ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1:\
suppressions=${CMAKE_CURRENT_SOURCE_DIR}/api_server_ubsan_suppressions.txt")
endif()
bench_test(api_server_tests
  SOURCES api_server_test.cpp
  LIBS bench_daemon PkgConfig::MODBUS
  LABELS daemon
  PROPERTIES ${api_server_environment}
  DEFINES "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"" "BENCHD_EXECUTABLE=\"$<TARGET_FILE:benchd>\""
          BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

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
set_property(GLOBAL APPEND PROPERTY bench_release_only benchd_soak_tests)

# The web console in a real browser: headless Chromium driven by Selenium (Debian's chromium,
# chromium-driver and python3-selenium) against two benchd and bench devsim; its screenshots at
# 1280x800 and 800x1200 go to test-artifacts/web-console/ (docs/web-console.md).
add_test(NAME web_console_browser
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/web_console_browser_test.py
                 --bench $<TARGET_FILE:bench> --benchd $<TARGET_FILE:benchd>
                 --source ${PROJECT_SOURCE_DIR}
                 --artifacts ${CMAKE_BINARY_DIR}/test-artifacts/web-console)
set_tests_properties(web_console_browser PROPERTIES LABELS "slow;browser" TIMEOUT 600 COST 2000)
