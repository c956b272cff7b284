# Google Benchmark programs; scripts/benchmarks runs them all and prints the figures.
# Each also runs once in the test suite (label perf), which keeps it building and working: the
# figures come from scripts/benchmarks, never from a timed test.
function(bench_benchmark name)
  add_executable(${name} ${ARGN})
  set_property(GLOBAL APPEND PROPERTY bench_release_only ${name})
  target_link_libraries(${name} PRIVATE bench::alignment bench::devices benchmark::benchmark
                                        bench_options)
  add_test(NAME ${name}_runs COMMAND ${name} --benchmark_min_time=0 --benchmark_repetitions=1)
  set_tests_properties(${name}_runs PROPERTIES LABELS perf)
endfunction()

bench_benchmark(alignment_benchmark alignment_benchmark.cpp)
bench_benchmark(imu_protocol_benchmark imu_protocol_benchmark.cpp)
bench_benchmark(can_benchmark can_benchmark.cpp)

# Round trip of the three-axis status poll against the turntable simulator (loopback TCP).
bench_benchmark(modbus_benchmark modbus_benchmark.cpp)
target_link_libraries(modbus_benchmark PRIVATE PkgConfig::MODBUS)
target_compile_definitions(modbus_benchmark PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The web console's load test (tests/perf/web_load.py prints the figures; docs/web-console.md):
# here 5 s of warm-up and 10 s measured, which keeps it working; the figures come from a run of
# 60 + 60 s by hand.
add_test(NAME web_load_runs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/web_load.py
                 --bench $<TARGET_FILE:bench> --benchd $<TARGET_FILE:benchd>
                 --source ${PROJECT_SOURCE_DIR} --warmup 5 --seconds 10)
set_tests_properties(web_load_runs PROPERTIES LABELS perf TIMEOUT 300)
