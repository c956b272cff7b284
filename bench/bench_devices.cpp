#include "bench/bench_devices.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>

#include "bench/bench_setup.hpp"
#include "devices/can/can_imu_source.hpp"
#include "devices/can/socketcan_transport.hpp"
#include "devices/can/socketcand_client.hpp"
#include "devices/can/transport.hpp"
#include "devices/clock.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/modbus/modbus_chamber.hpp"
#include "devices/modbus/modbus_power_switch.hpp"
#include "devices/modbus/modbus_turntable.hpp"
#include "devices/sim/simulated_bench.hpp"
#include "procedures/bench.hpp"

namespace bench {
namespace {

// The IMU source's queue: ten seconds of samples, far more than a monitor interval of the
// bench (0.5 s) plus a simulation slice brings.
constexpr double queue_seconds = 10.0;

// The Modbus drivers' response timeout is real time (libmodbus waits in select()), but on the
// in-process simulation's virtual clock no bench time passes while a request waits: the
// configured 200 ms measure only how long the host left the simulator's thread unscheduled, and
// on a loaded machine that once exceeded the three tries of a read, so a busy host passed for a
// turntable that stopped answering. In-process the timeout is at least this long: no host
// stalls a runnable thread for 2 s three times in a row, while a simulator silenced on purpose
// still times out (a suspender test waits 2 s a request instead of 0.2 s).
constexpr std::chrono::milliseconds simulated_response_floor{2000};

// The response timeouts of an in-process simulation's devices, raised to the floor.
void floor_response_timeouts(devices::config::BenchConfig& c) {
  for (devices::config::DeviceConfig* d :
       {c.turntable ? &*c.turntable : nullptr, c.chamber ? &*c.chamber : nullptr,
        c.power ? &c.power->device : nullptr}) {
    if (d == nullptr) continue;
    std::chrono::milliseconds& timeout = d->options.transport.response_timeout;
    timeout = std::max(timeout, simulated_response_floor);
  }
}

// "socketcan:IFACE" or "socketcand:HOST:PORT:BUS" (validated by the config loader).
std::unique_ptr<devices::can::Transport> open_link(asio::io_context& io,
                                                   const devices::config::ImuConfig& imu) {
  const std::string& link = imu.link;
  if (link.starts_with("socketcan:")) {
    devices::can::SocketCanOptions o;
    o.interface_name = link.substr(std::string("socketcan:").size());
    o.fd_frames = imu.framing.fd;
    return devices::can::SocketCanTransport::open(io, o);
  }
  const std::string rest = link.substr(std::string("socketcand:").size());
  const auto bus = rest.rfind(':');
  const auto port = bus == std::string::npos ? std::string::npos : rest.rfind(':', bus - 1);
  if (port == std::string::npos) {
    throw std::invalid_argument("imu.link '" + link + "' is not socketcand:HOST:PORT:BUS");
  }
  devices::can::SocketcandClientOptions o;
  o.host = rest.substr(0, port);
  o.port = static_cast<std::uint16_t>(std::stoul(rest.substr(port + 1, bus - port - 1)));
  o.channel = rest.substr(bus + 1);
  return devices::can::SocketcandClient::connect(io, o);
}

}  // namespace

struct BenchDevices::Parts {
  Parts(const devices::config::BenchConfig& given, double time_scale);
  ~Parts();
  Parts(const Parts&) = delete;
  Parts& operator=(const Parts&) = delete;

  std::unique_ptr<devices::sim::SimulatedBench> simulation;
  devices::config::BenchConfig config;         // the drivers keep references to its profiles
  std::unique_ptr<devices::Clock> real_clock;  // SteadyClock, or ScaledClock for bench devsim
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> guard;
  std::unique_ptr<devices::can::Transport> link;
  std::thread io_thread;
  std::unique_ptr<devices::modbus::ModbusTurntable> turntable;
  std::unique_ptr<devices::modbus::ModbusChamber> chamber;
  std::unique_ptr<devices::modbus::ModbusPowerSwitch> power;
  std::unique_ptr<devices::can::CanImuSource> imu;
  std::unique_ptr<procedures::Bench> bench;
};

BenchDevices::Parts::Parts(const devices::config::BenchConfig& given, double time_scale)
    : config(given), guard(io.get_executor()) {
  devices::config::BenchConfig& c = config;
  devices::Clock* bench_clock = nullptr;
  devices::can::Transport* imu_link = nullptr;
  if (given.simulation) {
    devices::sim::SimulatedImuOptions imu_options;
    imu_options.rate_hz = given.imu.rate_hz;
    imu_options.framing = given.imu.framing;
    imu_options.seed = given.simulation->seed;
    imu_options.model = devices::sim::simulated_imu_model(*given.simulation);
    simulation = std::make_unique<devices::sim::SimulatedBench>(given, imu_options, time_scale);
    c = simulation->config();  // the simulators' real addresses
    floor_response_timeouts(c);
    bench_clock = &simulation->clock();
    imu_link = &simulation->imu_link();
  } else {
    if (time_scale > 0.0) {
      real_clock = std::make_unique<devices::ScaledClock>(time_scale);
    } else {
      real_clock = std::make_unique<devices::SteadyClock>();
    }
    bench_clock = real_clock.get();
    link = open_link(io, given.imu);
    imu_link = link.get();
    io_thread = std::thread([this] { io.run(); });
  }
  if (c.turntable) {
    turntable = std::make_unique<devices::modbus::ModbusTurntable>(
        c.turntable->name, c.turntable->profile, c.turntable->endpoint, c.turntable->options,
        c.turntable_limits, *bench_clock);
  }
  if (c.chamber) {
    chamber = std::make_unique<devices::modbus::ModbusChamber>(
        c.chamber->name, c.chamber->profile, c.chamber->endpoint, c.chamber->options,
        c.chamber_limits, *bench_clock);
  }
  if (c.power) {
    power = std::make_unique<devices::modbus::ModbusPowerSwitch>(
        c.power->device.name, c.power->device.profile, c.power->device.endpoint,
        c.power->device.options, c.power->imu_output, c.power->imu_feedback, c.power->safe_state,
        *bench_clock);
  }
  const auto capacity = static_cast<std::size_t>(queue_seconds * c.imu.rate_hz);
  imu = std::make_unique<devices::can::CanImuSource>(*imu_link, c.imu.framing, c.imu.rate_hz,
                                                     capacity, *bench_clock);
  if (simulation) {
    simulation->set_delivery_counter([this] { return imu->stats().decode.frames; });
  }
  bench = std::make_unique<procedures::Bench>(bench_setup(c), *bench_clock, turntable.get(),
                                              chamber.get(), power.get(), *imu);
}

BenchDevices::Parts::~Parts() {
  if (simulation) simulation->set_delivery_counter({});
  bench.reset();
  turntable.reset();
  chamber.reset();
  power.reset();
  simulation.reset();  // its io thread delivers to imu: stopped before imu goes
  if (link) link->close();
  io.stop();
  if (io_thread.joinable()) io_thread.join();
}

BenchDevices::BenchDevices(const devices::config::BenchConfig& config, double time_scale)
    : parts_(std::make_unique<Parts>(config, time_scale)) {}

BenchDevices::~BenchDevices() = default;

procedures::Bench& BenchDevices::bench() noexcept {
  return *parts_->bench;
}

devices::sim::SimulatedBench* BenchDevices::simulation() noexcept {
  return parts_->simulation.get();
}

}  // namespace bench
