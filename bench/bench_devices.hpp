#pragma once

#include <memory>
#include <thread>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>

#include "devices/can/can_imu_source.hpp"
#include "devices/can/transport.hpp"
#include "devices/clock.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/modbus/modbus_chamber.hpp"
#include "devices/modbus/modbus_power_switch.hpp"
#include "devices/modbus/modbus_turntable.hpp"
#include "devices/sim/simulated_bench.hpp"
#include "procedures/bench.hpp"

namespace bench {

/// The bench of a bench config, assembled: the Modbus drivers, the IMU on its CAN link, and
/// the procedures' Bench over them. With a `simulation` section the simulators are started
/// first, in this process, and the same drivers talk to them over loopback Modbus TCP and the
/// in-host CAN socket pair, on the simulation's virtual clock.
class BenchDevices {
 public:
  /// \param time_scale  simulated benches: at most this many simulated seconds per real second
  ///                    (0: as fast as the bench keeps up); otherwise a bench served by
  ///                    `bench devsim --time-scale K` runs on a clock K times real time (0: real)
  /// \throws std::system_error when a link cannot be opened
  BenchDevices(const devices::config::BenchConfig& config, double time_scale);
  ~BenchDevices();
  BenchDevices(const BenchDevices&) = delete;
  BenchDevices& operator=(const BenchDevices&) = delete;

  procedures::Bench& bench() noexcept { return *bench_; }
  /// The simulation, or nullptr on hardware.
  devices::sim::SimulatedBench* simulation() noexcept { return simulation_.get(); }

 private:
  std::unique_ptr<devices::sim::SimulatedBench> simulation_;
  devices::config::BenchConfig config_;         // the drivers keep references to its profiles
  std::unique_ptr<devices::Clock> real_clock_;  // SteadyClock, or ScaledClock for bench devsim
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::unique_ptr<devices::can::Transport> link_;
  std::thread io_thread_;
  std::unique_ptr<devices::modbus::ModbusTurntable> turntable_;
  std::unique_ptr<devices::modbus::ModbusChamber> chamber_;
  std::unique_ptr<devices::modbus::ModbusPowerSwitch> power_;
  std::unique_ptr<devices::can::CanImuSource> imu_;
  std::unique_ptr<procedures::Bench> bench_;
};

}  // namespace bench
