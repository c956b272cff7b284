# Device interfaces, drivers, recordings and the simulated world (see README.md).
add_library(bench_devices
  atomic_file.cpp
  text_file.cpp
  clock.cpp
  recording/sample_csv.cpp
  sim/imu_model.cpp
  text.cpp)
add_library(bench::devices ALIAS bench_devices)
target_include_directories(bench_devices PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_devices PUBLIC bench::alignment PRIVATE bench_options)

# CAN: the IMU frame protocol, decoding and candump recordings.
target_sources(bench_devices PRIVATE
  can/can_imu_source.cpp
  can/candump_log.cpp
  can/imu_decoder.cpp
  can/imu_log.cpp
  can/imu_protocol.cpp
  sim/can_imu.cpp
  sim/frame_faults.cpp
  sim/imu_server.cpp)

# CAN transports: SocketCAN, the in-host socket pair and socketcand (devices/can/README.md).
target_sources(bench_devices PRIVATE
  can/record_transport.cpp
  can/seqpacket_transport.cpp
  can/socketcan_transport.cpp
  can/socketcand_client.cpp
  can/socketcand_codec.cpp
  can/socketcand_server.cpp
  can/transport_error.cpp)
target_link_libraries(bench_devices PUBLIC asio)

# Modbus devices: interfaces, limits, the libmodbus transport, register maps as data (YAML
# profiles), the three drivers, the bench config, the simulated world and its Modbus servers.
# Both imported targets are global: tests/ links them too.
find_package(yaml-cpp REQUIRED)  # target `yaml-cpp` (0.7; `yaml-cpp::yaml-cpp` only from 0.8)
set_target_properties(yaml-cpp PROPERTIES IMPORTED_GLOBAL TRUE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)  # no CMake config
target_sources(bench_devices PRIVATE
  status.cpp
  limits.cpp
  config/bench_config.cpp
  config/yaml_node.cpp
  modbus/codec.cpp
  modbus/device_link.cpp
  modbus/endpoint.cpp
  modbus/error.cpp
  modbus/modbus_chamber.cpp
  modbus/modbus_power_switch.cpp
  modbus/modbus_turntable.cpp
  modbus/profile_loader.cpp
  modbus/register_client.cpp
  modbus/register_map.cpp
  modbus/transport.cpp
  sim/modbus_chamber_model.cpp
  sim/modbus_relay_model.cpp
  sim/modbus_server.cpp
  sim/modbus_turntable_model.cpp
  sim/simulated_bench.cpp
  sim/world.cpp)
target_link_libraries(bench_devices PUBLIC yaml-cpp PRIVATE PkgConfig::MODBUS Threads::Threads)
