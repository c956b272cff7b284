#include "bench/bench_devices.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "bench/bench_setup.hpp"
#include "devices/can/socketcan_transport.hpp"
#include "devices/can/socketcand_client.hpp"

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

BenchDevices::BenchDevices(const devices::config::BenchConfig& config, double time_scale)
    : config_(config), guard_(io_.get_executor()) {
  devices::config::BenchConfig& c = config_;
  devices::Clock* clock = nullptr;
  devices::can::Transport* link = nullptr;
  if (config.simulation) {
    devices::sim::SimulatedImuOptions imu;
    imu.rate_hz = config.imu.rate_hz;
    imu.framing = config.imu.framing;
    imu.seed = config.simulation->seed;
    simulation_ = std::make_unique<devices::sim::SimulatedBench>(config, imu, time_scale);
    c = simulation_->config();  // the simulators' real addresses
    floor_response_timeouts(c);
    clock = &simulation_->clock();
    link = &simulation_->imu_link();
  } else {
    if (time_scale > 0.0) {
      real_clock_ = std::make_unique<devices::ScaledClock>(time_scale);
    } else {
      real_clock_ = std::make_unique<devices::SteadyClock>();
    }
    clock = real_clock_.get();
    link_ = open_link(io_, config.imu);
    link = link_.get();
    io_thread_ = std::thread([this] { io_.run(); });
  }
  if (c.turntable) {
    turntable_ = std::make_unique<devices::modbus::ModbusTurntable>(
        c.turntable->name, c.turntable->profile, c.turntable->endpoint, c.turntable->options,
        c.turntable_limits, *clock);
  }
  if (c.chamber) {
    chamber_ = std::make_unique<devices::modbus::ModbusChamber>(
        c.chamber->name, c.chamber->profile, c.chamber->endpoint, c.chamber->options,
        c.chamber_limits, *clock);
  }
  if (c.power) {
    power_ = std::make_unique<devices::modbus::ModbusPowerSwitch>(
        c.power->device.name, c.power->device.profile, c.power->device.endpoint,
        c.power->device.options, c.power->imu_output, c.power->imu_feedback, c.power->safe_state,
        *clock);
  }
  const auto capacity = static_cast<std::size_t>(queue_seconds * c.imu.rate_hz);
  imu_ = std::make_unique<devices::can::CanImuSource>(*link, c.imu.framing, c.imu.rate_hz, capacity,
                                                      *clock);
  if (simulation_) {
    simulation_->set_delivery_counter([this] { return imu_->stats().decode.frames; });
  }
  bench_ = std::make_unique<procedures::Bench>(bench_setup(c), *clock, turntable_.get(),
                                               chamber_.get(), power_.get(), *imu_);
}

BenchDevices::~BenchDevices() {
  if (simulation_) simulation_->set_delivery_counter({});
  bench_.reset();
  turntable_.reset();
  chamber_.reset();
  power_.reset();
  simulation_.reset();  // its io thread delivers to imu_: stopped before imu_ goes
  if (link_) link_->close();
  io_.stop();
  if (io_thread_.joinable()) io_thread_.join();
}

}  // namespace bench
