// `bench devsim`: the simulated devices alone, as servers, for a benchd or a third-party client.
#include <csignal>
#include <functional>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <pthread.h>

#include "bench/commands.hpp"
#include "devices/clock.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/sim/imu_server.hpp"
#include "devices/sim/simulated_bench.hpp"
#include "devices/sim/world.hpp"

namespace bench {
namespace {

struct DevsimOptions {
  std::string bench;
  double time_scale = 1.0;
  bool json = false;
  std::uint16_t imu_port = 0;
  double imu_rate_hz = 200.0;
  std::uint64_t imu_seed = 1;
  bool control = false;
};

/// One running simulator endpoint: what `bench devsim` prints, and what keeps it running.
/// Another transport (the IMU over socketcand) adds its own starter returning these.
struct RunningEndpoint {
  std::string device;    ///< the device's name in the bench config
  std::string protocol;  ///< "modbus-tcp", "modbus-rtu", ...
  std::string address;   ///< "127.0.0.1:40123" or a device path
  std::shared_ptr<void> server;
};

/// Starts one Modbus simulator for a configured device (its endpoint; port 0: a free one).
RunningEndpoint start_modbus(const devices::config::DeviceConfig& device,
                             devices::sim::World& world, devices::Clock& clock) {
  std::shared_ptr<devices::sim::ModbusServer> server =
      devices::sim::start_device_server(device, world, clock);
  return {device.name, server->endpoint().protocol(), server->endpoint().address(), server};
}

/// Starts the simulated IMU as a socketcand server (classic CAN framing, base id 0x100).
std::shared_ptr<devices::sim::SimulatedImuServer> start_imu(
    const DevsimOptions& o, const devices::config::BenchConfig& config,
    const devices::sim::ImuEnvironment& senses, devices::Clock& clock) {
  devices::sim::ImuServerOptions options;
  options.port = o.imu_port;
  options.rate_hz = o.imu_rate_hz;
  options.seed = o.imu_seed;
  return std::make_shared<devices::sim::SimulatedImuServer>(
      senses, alignment::Site{config.latitude_rad, config.height_m}, clock, options);
}

/// One `--control` line: "imu-drop P" (a frame of each sample lost with probability P),
/// "imu-silent S" (no frames for S simulated seconds) or "imu-clear". \return what it did, or
/// an error text.
std::string control(devices::sim::SimulatedImuServer& imu, const std::string& line) {
  std::istringstream in(line);
  std::string command;
  in >> command;
  double value = 0.0;
  const bool has_value = static_cast<bool>(in >> value);
  if (command == "imu-drop" && has_value && value >= 0.0 && value <= 1.0) {
    devices::sim::FrameFaultRates rates;
    rates.drop = value;
    imu.set_fault_rates(rates);
    return "ok imu-drop " + std::to_string(value);
  }
  if (command == "imu-silent" && has_value && value >= 0.0) {
    imu.go_silent(value);
    return "ok imu-silent " + std::to_string(value);
  }
  if (command == "imu-clear") {
    imu.set_fault_rates({});
    imu.go_silent(0.0);
    return "ok imu-clear";
  }
  return "error: '" + line + "' is not imu-drop P (0..1), imu-silent SECONDS or imu-clear";
}

void print(const RunningEndpoint& e, bool json) {
  if (json) {
    std::cout << nlohmann::json{{"device", e.device},
                                {"protocol", e.protocol},
                                {"address", e.address}}
                     .dump()
              << std::endl;  // flushed: tests and scripts read it while the servers run
  } else {
    std::cout << e.device << ' ' << e.protocol << ' ' << e.address << std::endl;
  }
}

void run_devsim(const DevsimOptions& o) {
  // Block the stop signals in every thread (the servers' threads inherit the mask), then wait
  // for one here.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const devices::config::BenchConfig config = devices::config::load_bench_config(o.bench);
  devices::sim::World world(devices::sim::world_config(config));
  devices::ScaledClock clock(o.time_scale);

  const devices::sim::WorldImuEnvironment senses(
      world);  // outlives the endpoints: the IMU's thread reads it
  std::vector<RunningEndpoint> endpoints;
  if (config.turntable) endpoints.push_back(start_modbus(*config.turntable, world, clock));
  if (config.chamber) endpoints.push_back(start_modbus(*config.chamber, world, clock));
  if (config.power) endpoints.push_back(start_modbus(config.power->device, world, clock));
  const std::shared_ptr<devices::sim::SimulatedImuServer> imu = start_imu(o, config, senses, clock);
  endpoints.push_back({"imu", "socketcand", imu->address(), imu});
  for (const RunningEndpoint& e : endpoints)
    print(e, o.json);
  if (o.control) {
    // Fault commands on standard input; the thread ends with the process (it may be blocked in
    // a read when the stop signal comes).
    std::thread([imu] {
      std::string line;
      while (std::getline(std::cin, line))
        std::cout << control(*imu, line) << std::endl;
    }).detach();
  }

  int signal = 0;
  sigwait(&stop_signals, &signal);
  // Returning stops every server (their destructors join the threads).
}

}  // namespace

void add_devsim_command(CLI::App& app) {
  auto options = std::make_shared<DevsimOptions>();
  CLI::App* cmd = app.add_subcommand(
      "devsim",
      "Run the simulated devices of a bench config as servers until SIGINT/SIGTERM; prints one "
      "line per endpoint: DEVICE PROTOCOL ADDRESS");
  cmd->add_option("--bench", options->bench, "Bench config (YAML), e.g. configs/bench.sim.yaml")
      ->required();
  cmd->add_option("--time-scale", options->time_scale,
                  "Simulated seconds per real second (the drivers must use the same)")
      ->check(CLI::Range(0.001, 100000.0))
      ->capture_default_str();
  cmd->add_flag("--json", options->json,
                "One JSON object per endpoint line: {\"device\", \"protocol\", \"address\"}");
  cmd->add_option("--imu-port", options->imu_port,
                  "TCP port of the simulated IMU's socketcand server (0: a free one)")
      ->capture_default_str();
  cmd->add_option("--imu-rate", options->imu_rate_hz, "Sample rate of the simulated IMU [Hz]")
      ->check(CLI::Range(10.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--imu-seed", options->imu_seed, "Random seed of the simulated IMU")
      ->capture_default_str();
  cmd->add_flag("--control", options->control,
                "Read IMU fault commands on standard input, one per line: imu-drop P, "
                "imu-silent SECONDS, imu-clear (Modbus faults go through the simulators' "
                "registers 65280-65285)");
  cmd->callback([options] { run_devsim(*options); });
}

}  // namespace bench
