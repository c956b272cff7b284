find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# One test executable per part; every test is discovered by ctest, and runs in a process of its
# own. ONE_PROCESS: the executable is one ctest test instead, for suites whose tests share a
# costly SetUpTestSuite (a campaign run) that a process per test would repeat. PROPERTIES: more
# ctest properties of its tests.
function(bench_test name)
  cmake_parse_arguments(arg "ONE_PROCESS" "" "SOURCES;LIBS;LABELS;DEFINES;PROPERTIES" ${ARGN})
  # Slow tests run in the release build only (the ASan run leaves them out): not built there.
  if(BENCH_SANITIZE AND "slow" IN_LIST arg_LABELS)
    return()
  endif()
  add_executable(${name} ${arg_SOURCES})
  if("slow" IN_LIST arg_LABELS)
    set_property(GLOBAL APPEND PROPERTY bench_release_only ${name})
  endif()
  target_link_libraries(${name} PRIVATE ${arg_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
                                        nlohmann_json::nlohmann_json Eigen3::Eigen asio bench_options)
  target_compile_definitions(${name} PRIVATE ${arg_DEFINES})
  # The libraries carry libFuzzer's coverage for the harnesses; the tests' own code needs none.
  if(BENCH_FUZZ)
    target_compile_options(${name} PRIVATE -fno-sanitize=fuzzer-no-link)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})  # "tests/process.hpp" etc.
  # The headers every test parses are compiled once, by the first test program, and reused by
  # the others (a third of each test's compile time). A reused header needs the same definitions
  # everywhere, hence the libraries every test links.
  get_property(pch_owner GLOBAL PROPERTY bench_test_pch_owner)
  if(pch_owner)
    target_precompile_headers(${name} REUSE_FROM ${pch_owner})
  else()
    target_precompile_headers(${name} PRIVATE
      <gtest/gtest.h> <gmock/gmock.h> <nlohmann/json.hpp> <Eigen/Dense>
      <filesystem> <fstream> <string> <vector>)
    set_property(GLOBAL PROPERTY bench_test_pch_owner ${name})
  endif()
  # A hung test fails after 5 minutes instead of stalling the run.
  set(properties TIMEOUT 300)
  if(arg_LABELS)
    list(APPEND properties LABELS "${arg_LABELS}")
  endif()
  # The long runs start first (ctest runs the costliest first), so that none is left running
  # alone at the end of a parallel run; the daemon's mostly wait on accelerated real time.
  if("slow" IN_LIST arg_LABELS OR "daemon" IN_LIST arg_LABELS OR arg_ONE_PROCESS)
    list(APPEND properties COST 1000)
  endif()
  list(APPEND properties ${arg_PROPERTIES})  # last: they override the defaults above
  if(arg_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES ${properties})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
  endif()
endfunction()

bench_test(alignment_tests
  SOURCES
    alignment/attitude_test.cpp
    alignment/bias_figures_test.cpp
    alignment/compensation_test.cpp
    alignment/earth_test.cpp
    alignment/error_theory_test.cpp
    alignment/sensor_model_test.cpp
    alignment/strapdown_test.cpp
    alignment/warmup_test.cpp
  LIBS bench::alignment bench::devices)

# The error theory at every test heading and the Allan curves of long records: 3 s in the release
# build, two minutes under ASan, which runs the same fine alignment and Allan code in the campaign
# and bench align / bench allan tests.
bench_test(alignment_record_tests
  SOURCES
    alignment/allan_test.cpp
    alignment/fine_alignment_test.cpp
  LIBS bench::alignment bench::devices
  LABELS slow)

bench_test(alignment_statistics_tests
  SOURCES alignment/warm_cold_statistics_test.cpp
  LIBS bench::alignment bench::devices
  LABELS slow)

bench_test(warmup_robustness_tests
  SOURCES alignment/warmup_robustness_test.cpp
  LIBS bench::alignment bench::devices
  LABELS slow)

# The leave-one-out check over many simulated calibrations: its false-fail rate.
bench_test(cross_validation_tests
  SOURCES reports/cross_validation_test.cpp
  LIBS bench::reports bench::devices
  LABELS slow)

# A 4-hour static record of the simulated IMU through the characterisation figures.
bench_test(characterisation_statistics_tests
  SOURCES alignment/characterisation_statistics_test.cpp
  LIBS bench::reports bench::devices
  LABELS slow
  ONE_PROCESS)  # its two records are made once, for all its tests

bench_test(devices_tests
  SOURCES
    devices/atomic_file_test.cpp
    devices/decode_counts_test.cpp
    devices/text_file_test.cpp
    devices/clock_test.cpp
    devices/imu_model_test.cpp
    devices/sample_csv_test.cpp
    devices/text_test.cpp
  LIBS bench::devices
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

bench_test(can_protocol_tests
  SOURCES
    devices/can/candump_log_test.cpp
    devices/can/imu_log_test.cpp
    devices/can/imu_decoder_test.cpp
  LIBS bench::devices nlohmann_json::nlohmann_json)
target_compile_definitions(can_protocol_tests PRIVATE
  BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PYTHON3="/usr/bin/python3")

# CAN transports: in-host pair, SocketCAN (skipped without vcan), socketcand and python-can.
bench_test(can_transport_tests
  SOURCES devices/can/transport_test.cpp
  LIBS bench::devices asio nlohmann_json::nlohmann_json)
target_compile_definitions(can_transport_tests PRIVATE
  CAN_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}/devices/can" PYTHON3="/usr/bin/python3")

# The IMU frame path end to end: simulated IMU -> in-host CAN pair -> reader and recorder, and
# the in-process simulated bench that carries it in `bench run`.
bench_test(can_frame_path_tests
  SOURCES devices/can/imu_frame_path_test.cpp devices/simulated_bench_test.cpp
  LIBS bench::devices asio nlohmann_json::nlohmann_json)
target_compile_definitions(can_frame_path_tests PRIVATE
  BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PYTHON3="/usr/bin/python3")

# Modbus devices: codec, profiles and bench configs, the simulated world (no sockets).
bench_test(modbus_unit_tests
  SOURCES
    devices/modbus/codec_test.cpp
    devices/modbus/profile_config_test.cpp
    devices/modbus/world_test.cpp
  LIBS bench::devices)
target_compile_definitions(modbus_unit_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                     SOCAT="/usr/bin/socat")

# Modbus drivers against their simulators through real sockets (TCP loopback, RTU over socat).
bench_test(modbus_device_tests
  SOURCES
    devices/modbus/chamber_power_test.cpp
    devices/modbus/turntable_driver_test.cpp
  LIBS bench::devices PkgConfig::MODBUS)
target_compile_definitions(modbus_device_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       SOCAT="/usr/bin/socat")

# Programs that are not the project's drivers: mbpoll (a third-party Modbus client) against the
# simulators, and the built `bench devsim` against the project's drivers.
bench_test(modbus_client_tests
  SOURCES
    devices/modbus/devsim_test.cpp
    devices/modbus/third_party_client_test.cpp
  LIBS bench::devices nlohmann_json::nlohmann_json)
target_compile_definitions(modbus_client_tests PRIVATE
  BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SOCAT="/usr/bin/socat" MBPOLL="/usr/bin/mbpoll"
  "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"")
add_dependencies(modbus_client_tests bench)

# `bench devsim` serving the simulated IMU over socketcand, read from another process.
bench_test(can_devsim_tests
  SOURCES devices/can/devsim_imu_test.cpp
  LIBS bench::devices asio PkgConfig::MODBUS)
target_compile_definitions(can_devsim_tests PRIVATE
  BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"")
add_dependencies(can_devsim_tests bench)

# The campaigns are checked against the shipped bench config as bench/ hands it over.
bench_test(campaign_tests
  SOURCES procedures/campaign_test.cpp
  LIBS bench::cli)
target_compile_definitions(campaign_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The store tests look at the SQLite file directly too (schema version, journal mode).
find_package(SQLite3 REQUIRED)
bench_test(store_tests
  SOURCES procedures/store_test.cpp
  LIBS bench::procedures SQLite::SQLite3)
target_compile_definitions(store_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

bench_test(report_tests
  SOURCES
    reports/characterisation_test.cpp
    reports/report_test.cpp
    reports/results_csv_test.cpp
    reports/svg_plot_test.cpp
  LIBS bench::reports nlohmann_json::nlohmann_json)
# The HTML report rendered by headless Chromium; its figures parsed by Python's XML parser.
bench_test(report_render_tests
  SOURCES reports/html_report_test.cpp
  LIBS bench::reports
  DEFINES CHROMIUM="/usr/bin/chromium" PYTHON3="/usr/bin/python3")

# The results CSV tests read the paper's tables from tests/reports/data.
target_compile_definitions(report_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# bench realign end to end: the golden campaign run once and re-aligned by the real bench.
bench_test(realign_tests ONE_PROCESS
  SOURCES reports/realign_test.cpp
  LIBS bench::alignment
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"")
add_dependencies(realign_tests bench)

# The golden outputs (tests/golden, scripts/golden): the fixed-seed golden campaign and its
# re-alignment through the real bench, their report.md and report.csv against the committed ones,
# to the last digit. Release only: the committed numbers are the release build's, and report.csv
# holds every double exactly.
if(NOT BENCH_SANITIZE)
  add_test(NAME Golden.ReportMatchesTheCommittedOutputs
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/golden --check --exe $<TARGET_FILE:bench>)
  set_tests_properties(Golden.ReportMatchesTheCommittedOutputs PROPERTIES TIMEOUT 300
                       LABELS golden)
endif()

bench_test(campaign_run_tests
  SOURCES procedures/campaign_run_test.cpp
  LIBS bench::cli SQLite::SQLite3)
target_compile_definitions(campaign_run_tests PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  "BENCH_EXECUTABLE=\"$<TARGET_FILE:bench>\"")

bench_test(campaign_determinism_tests
  SOURCES procedures/determinism_test.cpp
  LIBS bench::cli
  LABELS slow
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The overnight campaign on the simulated bench, its calibrations included (a minute and a half).
bench_test(characterisation_tests
  SOURCES procedures/characterisation_test.cpp
  LIBS bench::cli
  LABELS slow
  ONE_PROCESS  # one campaign run for all its tests
  PROPERTIES COST 1500  # the second longest of the release-only tests: it starts second
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A short calibration and cold series twice, the chamber's air reading 0.1 deg C high and low.
bench_test(chamber_offset_tests
  SOURCES procedures/chamber_offset_test.cpp
  LIBS bench::cli
  LABELS slow
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

bench_test(paper_all_tests
  SOURCES procedures/paper_all_test.cpp
  LIBS bench::cli
  LABELS slow
  PROPERTIES COST 2000  # the longest of the release-only tests: it starts first
  DEFINES BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_subdirectory(bench)
if(BENCH_BENCHMARKS)
  add_subdirectory(perf)
endif()
if(BENCH_FUZZ)
  add_subdirectory(fuzz)
endif()

# The layering check (scripts/check-layers, docs/development.md "Layers"): the tree passes, and
# includes planted in a temporary tree fail with their file, line and edge.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering_check
         COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tests/lint/check_layers_test.py)
set_tests_properties(layering_check PROPERTIES TIMEOUT 120)

# What the release build alone runs or builds (the sanitizer build leaves it out): the slow-labelled
# tests, the benchmarks, the golden outputs' bench, the soak. CI builds this target in the release
# preset and runs the test preset release-only; every other test runs in the asan preset.
if(NOT BENCH_SANITIZE)
  get_property(release_only GLOBAL PROPERTY bench_release_only)
  add_custom_target(release_only)
  add_dependencies(release_only bench benchd ${release_only})
endif()
