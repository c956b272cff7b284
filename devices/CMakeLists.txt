# devices/ by role (README.md): the interfaces every layer above compiles against, then the
# drivers, the simulators and the config loader, each its own target. procedures/ and reports/
# link bench::devices_api (and reports the recording reader of bench::devices_can_codec) only;
# the layering is checked by scripts/check-layers (docs/development.md, "Layers").

# The device interfaces and plain value types: no third-party header beyond the standard
# library and Eigen (through alignment/).
add_library(bench_devices_api
  atomic_file.cpp
  clock.cpp
  limits.cpp
  recording/sample_csv.cpp
  status.cpp
  text.cpp
  text_file.cpp)
add_library(bench::devices_api ALIAS bench_devices_api)
target_include_directories(bench_devices_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bench_devices_api PUBLIC bench::alignment PRIVATE bench_options)

# The YAML reader (config/yaml_node.hpp): yaml-cpp stays behind its header, so campaigns,
# coefficient files and the daemon's config are read with it without the include.
find_package(yaml-cpp REQUIRED)  # target `yaml-cpp` (0.7; `yaml-cpp::yaml-cpp` only from 0.8)
set_target_properties(yaml-cpp PROPERTIES IMPORTED_GLOBAL TRUE)  # tests/ links it too
add_library(bench_devices_yaml config/yaml_node.cpp)
add_library(bench::devices_yaml ALIAS bench_devices_yaml)
# Its header needs nothing of the project: InputError, what it throws, is the caller's to include.
target_link_libraries(bench_devices_yaml PRIVATE bench::devices_api yaml-cpp bench_options)

# The IMU's CAN protocol without I/O: frames, decoding, candump logs and IMU recordings. Its
# headers need <linux/can.h> (struct can_frame), the kernel's UAPI header, and no library.
add_library(bench_devices_can_codec
  can/candump_log.cpp
  can/imu_decoder.cpp
  can/imu_log.cpp
  can/imu_protocol.cpp)
add_library(bench::devices_can_codec ALIAS bench_devices_can_codec)
target_link_libraries(bench_devices_can_codec PUBLIC bench::devices_api PRIVATE bench_options)

# CAN transports (SocketCAN, the in-host socket pair, socketcand) and the IMU source over them:
# their headers hold Asio objects, hence PUBLIC asio (devices/can/README.md).
add_library(bench_devices_can
  can/can_imu_source.cpp
  can/record_transport.cpp
  can/seqpacket_transport.cpp
  can/socketcan_transport.cpp
  can/socketcand_client.cpp
  can/socketcand_codec.cpp
  can/socketcand_server.cpp
  can/transport_error.cpp)
add_library(bench::devices_can ALIAS bench_devices_can)
target_link_libraries(bench_devices_can PUBLIC bench::devices_can_codec asio
                                        PRIVATE bench_options)

# Modbus: the libmodbus transport (its header stays in the .cpp files), register maps as data
# (YAML profiles), the three drivers. Imported targets are global: tests/ links them too.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET GLOBAL libmodbus)  # no CMake config
add_library(bench_devices_modbus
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
  modbus/transport.cpp)
add_library(bench::devices_modbus ALIAS bench_devices_modbus)
target_link_libraries(bench_devices_modbus PUBLIC bench::devices_api
                                           PRIVATE bench::devices_yaml PkgConfig::MODBUS
                                                   Threads::Threads bench_options)

# The bench config loader (docs/bench-config.md): its types name Modbus endpoints and register
# maps, hence PUBLIC Modbus (whose headers have no libmodbus).
add_library(bench_devices_config config/bench_config.cpp)
add_library(bench::devices_config ALIAS bench_devices_config)
target_link_libraries(bench_devices_config PUBLIC bench::devices_modbus
                                           PRIVATE bench::devices_yaml bench_options)

# The simulated world and its simulators: the IMU model, the Modbus servers, the IMU on CAN and
# the in-process simulated bench (its header holds an io_context and a bench config).
add_library(bench_devices_sim
  sim/can_imu.cpp
  sim/frame_faults.cpp
  sim/imu_model.cpp
  sim/imu_server.cpp
  sim/modbus_chamber_model.cpp
  sim/modbus_relay_model.cpp
  sim/modbus_server.cpp
  sim/modbus_turntable_model.cpp
  sim/simulated_bench.cpp
  sim/world.cpp)
add_library(bench::devices_sim ALIAS bench_devices_sim)
target_link_libraries(bench_devices_sim PUBLIC bench::devices_config bench::devices_can asio
                                        PRIVATE PkgConfig::MODBUS Threads::Threads bench_options)

# Every devices target: what bench/ (the composition root) and the device tests link.
add_library(bench_devices INTERFACE)
add_library(bench::devices ALIAS bench_devices)
target_link_libraries(bench_devices INTERFACE bench::devices_api bench::devices_yaml
                                              bench::devices_can_codec bench::devices_can
                                              bench::devices_modbus bench::devices_config
                                              bench::devices_sim)
