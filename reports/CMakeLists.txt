# Campaign reports from the store or from a results CSV (README.md).
# cmark-gfm (libcmark-gfm-dev, with its table extension) renders report.md into report.html.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CMARK_GFM REQUIRED IMPORTED_TARGET libcmark-gfm)

add_library(bench_reports
  exports.cpp
  figures.cpp
  format.cpp
  recordings.cpp
  report.cpp
  report_csv.cpp
  report_json.cpp
  report_md.cpp
  results_csv.cpp
  svg_plot.cpp
  write_report.cpp)
add_library(bench::reports ALIAS bench_reports)
target_include_directories(bench_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_reports PUBLIC bench::procedures bench::devices
                                    PRIVATE nlohmann_json::nlohmann_json PkgConfig::CMARK_GFM
                                            bench_options)
