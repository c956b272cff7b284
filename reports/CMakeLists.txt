# Campaign reports from the store or from a results CSV (README.md).
# cmark-gfm (libcmark-gfm-dev, with its table extension) renders report.md into report.html.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CMARK_GFM REQUIRED IMPORTED_TARGET libcmark-gfm)

add_library(bench_reports
  characterisation.cpp
  exports.cpp
  figures.cpp
  format.cpp
  realign.cpp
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
# The recordings are read by the CAN codec's IMU log reader (devices/can/imu_log.hpp, plain
# types in its header); nothing of the transports, drivers or simulators. Re-alignment runs on
# a worker per core.
# nlohmann's JSON is in the figures' interface (characterisation.hpp: bench allan --json).
target_link_libraries(bench_reports PUBLIC bench::procedures bench::devices_api
                                           nlohmann_json::nlohmann_json
                                    PRIVATE bench::devices_can_codec
                                            PkgConfig::CMARK_GFM Threads::Threads bench_options)
