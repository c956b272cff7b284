# The command-line tool `bench` and the daemon `benchd`: the composition root. Their parts are
# libraries too, so that tests run a campaign on the same assembled bench.
find_package(spdlog REQUIRED)
add_library(bench_cli STATIC align_command.cpp bench_devices.cpp bench_setup.cpp
                             campaign_session.cpp coefficients_command.cpp
                             daemon_commands.cpp devsim_command.cpp realign_command.cpp
                             recordings.cpp report_command.cpp run_command.cpp sim_imu_command.cpp
                             daemon/api_client.cpp)
add_library(bench::cli ALIAS bench_cli)
target_include_directories(bench_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_cli PUBLIC bench::alignment bench::devices bench::procedures
                                       bench::reports CLI11::CLI11 nlohmann_json::nlohmann_json
                                PRIVATE bench_options)

add_executable(bench main.cpp)
target_link_libraries(bench PRIVATE bench::cli bench_options)

# benchd: the daemon's services (docs/daemon.md).
add_library(bench_daemon STATIC daemon/api_server.cpp daemon/campaign_worker.cpp
                                daemon/control_api.cpp daemon/daemon_config.cpp daemon/queue.cpp
                                daemon/daemon_log.cpp daemon/notifier.cpp)
target_link_libraries(bench_daemon PUBLIC bench::cli spdlog::spdlog PRIVATE bench_options)

add_executable(benchd daemon/benchd_main.cpp)
target_link_libraries(benchd PRIVATE bench_daemon bench_options)
