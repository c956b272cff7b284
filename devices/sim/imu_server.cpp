#include "devices/sim/imu_server.hpp"

#include <chrono>
#include <stdexcept>

namespace devices::sim {

SimulatedImuServer::SimulatedImuServer(const ImuEnvironment& world, const alignment::Site& site,
                                       Clock& clock, const ImuServerOptions& options)
    : clock_(clock), guard_(io_.get_executor()) {
  if (options.framing.fd) {
    throw std::invalid_argument("the simulated IMU over socketcand needs classic CAN framing");
  }
  can::SocketcandServerOptions server_options;
  server_options.address = options.address;
  server_options.port = options.port;
  server_ = can::SocketcandServer::open(io_, server_options);
  imu_ = std::make_unique<SimulatedCanImu>(
      options.model, site, options.rate_hz, options.seed, world,
      [this](const can::Frame& f) { return server_->broadcast(f); }, options.framing);
  io_thread_ = std::thread([this] { io_.run(); });
  const auto interval = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options.rate_hz));
  sim_thread_ = std::thread([this, interval] {
    auto next = clock_.now();
    while (!stop_) {
      next += interval;
      clock_.sleep_until(next);
      const std::lock_guard lock(imu_mutex_);
      imu_->advance_to(std::chrono::duration<double>(next.time_since_epoch()).count());
    }
  });
}

SimulatedImuServer::~SimulatedImuServer() {
  stop_ = true;
  sim_thread_.join();
  server_->close();
  io_.stop();
  io_thread_.join();
}

void SimulatedImuServer::set_fault_rates(const FrameFaultRates& rates) {
  const std::lock_guard lock(imu_mutex_);
  imu_->set_fault_rates(rates);
}

void SimulatedImuServer::go_silent(double duration_s) {
  const std::lock_guard lock(imu_mutex_);
  imu_->go_silent(duration_s);
}

std::string SimulatedImuServer::address() const {
  return server_->endpoint();
}

}  // namespace devices::sim
