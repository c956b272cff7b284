# The command-line tool `bench` (later also the daemon `benchd`): the composition root. Its
# commands are a library too, so that tests run a campaign on the same assembled bench.
add_library(bench_cli STATIC align_command.cpp bench_devices.cpp coefficients_command.cpp
                             devsim_command.cpp
                             recordings.cpp report_command.cpp run_command.cpp sim_imu_command.cpp)
add_library(bench::cli ALIAS bench_cli)
target_include_directories(bench_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_cli PUBLIC bench::alignment bench::devices bench::procedures
                                       bench::reports CLI11::CLI11 nlohmann_json::nlohmann_json
                                PRIVATE bench_options)

add_executable(bench main.cpp)
target_link_libraries(bench PRIVATE bench::cli bench_options)
