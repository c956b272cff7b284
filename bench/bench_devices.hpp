#pragma once

#include <memory>

namespace devices::config {
struct BenchConfig;
}
namespace devices::sim {
class SimulatedBench;
}
namespace procedures {
class Bench;
}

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

  procedures::Bench& bench() noexcept;
  /// The simulation, or nullptr on hardware.
  devices::sim::SimulatedBench* simulation() noexcept;

 private:
  // The simulators, the links, the drivers and their event loop (bench_devices.cpp): out of this
  // header, which every command and daemon source includes, so Asio and the device layers are
  // parsed where the bench is assembled only.
  struct Parts;
  std::unique_ptr<Parts> parts_;
};

}  // namespace bench
