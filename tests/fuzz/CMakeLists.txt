# libFuzzer harnesses (BENCH_FUZZ, in the asan preset): one program per parser, each linking only
# the libraries its entry point is in. scripts/fuzz builds and runs them (docs/development.md).
function(bench_fuzzer name)
  cmake_parse_arguments(arg "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${arg_LIBS} bench_options)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

bench_fuzzer(api_request_fuzzer LIBS bench_daemon)
bench_fuzzer(bench_config_fuzzer LIBS bench::devices)
bench_fuzzer(campaign_fuzzer LIBS bench::cli)
bench_fuzzer(sample_csv_fuzzer LIBS bench::devices)
bench_fuzzer(results_csv_fuzzer LIBS bench::reports)
bench_fuzzer(candump_fuzzer LIBS bench::devices)
bench_fuzzer(imu_decoder_fuzzer LIBS bench::devices)
bench_fuzzer(modbus_reply_fuzzer LIBS bench::devices)
