# What a trial is: campaigns, their steps and series, the runner and the store (README.md).
find_package(SQLite3 REQUIRED)  # CMake's FindSQLite3: target SQLite::SQLite3
add_library(bench_procedures
  bench.cpp
  calibration.cpp
  characterisation.cpp
  campaign.cpp
  plan.cpp
  records.cpp
  runner.cpp
  store/coefficient_files.cpp
  store/runner_lock.cpp
  store/schema.cpp
  store/sqlite.cpp
  store/store.cpp
  trial.cpp
  verdict.cpp)
add_library(bench::procedures ALIAS bench_procedures)
target_include_directories(bench_procedures PUBLIC ${PROJECT_SOURCE_DIR})
# The device interfaces only (docs/development.md, "Layers"): the bench's devices come in through
# them, its config as a procedures::BenchSetup (bench_setup.hpp). Campaigns and coefficient files
# are read with the YAML reader; store/coefficient_files.cpp writes coefficient files with
# yaml-cpp's emitter.
target_link_libraries(bench_procedures PUBLIC bench::alignment bench::devices_api
                                       PRIVATE bench::devices_yaml yaml-cpp SQLite::SQLite3
                                               nlohmann_json::nlohmann_json bench_options)
