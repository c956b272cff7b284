#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>

#include "devices/can/seqpacket_transport.hpp"
#include "devices/clock.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/sim/can_imu.hpp"
#include "devices/sim/modbus_server.hpp"
#include "devices/sim/world.hpp"

namespace devices::sim {

/// The world as the simulated IMU senses it: the table's attitude, the chamber's air, the relay.
class WorldImuEnvironment final : public ImuEnvironment {
 public:
  explicit WorldImuEnvironment(const World& world) : world_(world) {}
  alignment::Euler table_angles() const override { return world_.table_angles(); }
  double air_temp_c() const override { return world_.air_temp_c(); }
  bool imu_powered() const override { return world_.imu_powered(); }

 private:
  const World& world_;
};

/// The world's constants for a bench config: the relay output that powers the IMU, the chamber
/// reading's offset.
WorldConfig world_config(const config::BenchConfig& bench);

/// The simulated IMU's error model for a bench config's `simulation`: the shipped unit, or one
/// drawn by its unit_seed, with the thermal constants it sets.
ImuErrorModel simulated_imu_model(const config::SimulationConfig& simulation);

/// Starts the Modbus simulator of one configured device (its endpoint; TCP port 0: a free one),
/// serving its profile from the world: what `bench devsim` and the in-process bench run.
std::unique_ptr<ModbusServer> start_device_server(const config::DeviceConfig& device, World& world,
                                                  Clock& clock);

/// The simulated IMU of an in-process bench (bench config `imu` and `simulation`).
struct SimulatedImuOptions {
  double rate_hz = 200.0;
  can::ImuFraming framing;
  std::uint64_t seed = 1;
  ImuErrorModel model;
};

/// A whole simulated bench in the bench's own process: the world, its Modbus servers on
/// loopback (the drivers talk to them as to real devices), and the simulated IMU on one end of
/// an in-host CAN socket pair whose other end the bench reads, all on a VirtualClock.
///
/// The clock's step advances the world and the IMU, in slices of at most `slice` while the IMU
/// is powered (so that a slice's frames fit the socket pair's buffer), sends the slice's frames
/// in one batch, and returns only when the bench has received every frame sent: the stepping
/// thread runs the link's io_context, so the bench end's receive handler runs on it, during the
/// step, and no frame is ever lost for speed. Results therefore depend neither on the machine's
/// speed nor on the clock's pace.
class SimulatedBench {
 public:
  /// Starts the servers of every device in `bench` (endpoints with port 0 get free ports).
  /// \throws std::system_error when a port cannot be opened.
  SimulatedBench(const config::BenchConfig& bench, const SimulatedImuOptions& imu,
                 double max_speed = 0.0);
  ~SimulatedBench();
  SimulatedBench(const SimulatedBench&) = delete;
  SimulatedBench& operator=(const SimulatedBench&) = delete;

  /// The bench's clock.
  VirtualClock& clock() noexcept { return clock_; }
  /// The bench config with the simulators' real addresses in place of port 0.
  const config::BenchConfig& config() const noexcept { return config_; }
  /// The bench's end of the IMU's CAN link; its frames arrive on the thread that steps the
  /// clock, while it steps.
  can::Transport& imu_link() noexcept { return *pair_.b; }
  /// How many IMU frames the bench has received so far (from its IMU source): each clock step
  /// waits until the count reaches the frames sent.
  void set_delivery_counter(std::function<std::uint64_t()> received);

  /// The truth, and fault injection, for tests.
  World& world() noexcept { return world_; }
  SimulatedCanImu& imu() noexcept { return *imu_; }
  /// The Modbus server of a device by its config name, or nullptr.
  ModbusServer* server(const std::string& device) noexcept;
  /// Steps that gave up waiting for their frames to be received (a stalled consumer).
  std::uint64_t delivery_timeouts() const noexcept { return delivery_timeouts_; }
  /// IMU frames sent to the bench, and those the link refused (a full socket buffer).
  std::uint64_t frames_sent() const noexcept { return frames_sent_; }
  std::uint64_t send_errors() const noexcept { return send_errors_; }

 private:
  Clock::time_point step(Clock::time_point from, Clock::time_point to);
  void keep_servers_beside_stepping_thread();
  void wait_delivered();

  World world_;
  VirtualClock clock_;
  WorldImuEnvironment senses_;
  config::BenchConfig config_;
  std::vector<std::unique_ptr<ModbusServer>> servers_;
  int servers_cpu_ = -1;  // the CPU the servers' threads are kept on (-1: any)
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  can::SeqpacketTransport::Pair pair_;
  std::unique_ptr<SimulatedCanImu> imu_;
  std::function<std::uint64_t()> received_;
  std::vector<can::Frame> outbox_;  // the IMU's frames of the current step
  std::uint64_t frames_sent_ = 0;
  std::uint64_t send_errors_ = 0;
  std::uint64_t delivery_timeouts_ = 0;
};

}  // namespace devices::sim
