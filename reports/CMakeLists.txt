# Campaign reports from the store or from a results CSV (README.md).
add_library(bench_reports report.cpp results_csv.cpp svg_plot.cpp)
add_library(bench::reports ALIAS bench_reports)
target_include_directories(bench_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_reports PUBLIC bench::procedures bench::devices
                                    PRIVATE nlohmann_json::nlohmann_json bench_options)
