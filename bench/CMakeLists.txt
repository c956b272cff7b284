# The command-line tool `bench` (later also the daemon `benchd`): the composition root.
add_executable(bench main.cpp align_command.cpp bench_devices.cpp devsim_command.cpp
                     recordings.cpp run_command.cpp sim_imu_command.cpp)
target_link_libraries(bench PRIVATE bench::alignment bench::devices bench::procedures
                                    bench::reports CLI11::CLI11
                                    nlohmann_json::nlohmann_json bench_options)
