#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>

#include "devices/can/socketcand_server.hpp"
#include "devices/clock.hpp"
#include "devices/sim/can_imu.hpp"

namespace devices::sim {

/// Settings of the simulated IMU served over socketcand.
struct ImuServerOptions {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;   ///< 0: a free port
  can::ImuFraming framing;  ///< classic only: socketcand carries no CAN FD
  double rate_hz = 200.0;
  std::uint64_t seed = 1;
  ImuErrorModel model;
};

/// The simulated IMU as a socketcand server, as `bench devsim` runs it: its frames go to every
/// client in raw mode (python-can, SocketcandClient). A thread steps the IMU on the project's
/// clock every sample interval of that clock, so a ScaledClock speeds it up.
class SimulatedImuServer {
 public:
  /// \throws std::system_error when the port cannot be opened; std::invalid_argument for FD.
  SimulatedImuServer(const ImuEnvironment& world, const alignment::Site& site, Clock& clock,
                     const ImuServerOptions& options);
  ~SimulatedImuServer();
  SimulatedImuServer(const SimulatedImuServer&) = delete;
  SimulatedImuServer& operator=(const SimulatedImuServer&) = delete;

  /// "127.0.0.1:PORT".
  std::string address() const;

  /// Injects frame faults at these rates from now on (any thread).
  void set_fault_rates(const FrameFaultRates& rates);
  /// Keeps the IMU off the bus for `duration_s` of the clock (any thread).
  void go_silent(double duration_s);

 private:
  Clock& clock_;
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::unique_ptr<can::SocketcandServer> server_;
  std::mutex imu_mutex_;  // the IMU against fault injection from other threads
  std::unique_ptr<SimulatedCanImu> imu_;
  std::atomic<bool> stop_{false};
  std::thread io_thread_;
  std::thread sim_thread_;
};

}  // namespace devices::sim
