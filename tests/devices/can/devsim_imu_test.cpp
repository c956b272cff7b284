// `bench devsim` serves the simulated IMU over socketcand: a bench (here the project's
// SocketcandClient and CAN reader) reads it from another process once the relay powers it.
#include <csignal>
#include <sstream>
#include <thread>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <gtest/gtest.h>
#include <modbus.h>

#include "devices/can/can_imu_source.hpp"
#include "devices/can/socketcand_client.hpp"
#include "tests/process.hpp"

namespace {

using namespace std::chrono_literals;

std::pair<std::string, int> host_port(const std::string& address) {
  const auto colon = address.rfind(':');
  return {address.substr(0, colon), std::stoi(address.substr(colon + 1))};
}

TEST(DevsimImu, StreamsTheSimulatedImuOverSocketcandOnceTheRelayPowersIt) {
  test_process::Child devsim(
      {BENCH_EXECUTABLE, "devsim", "--bench", BENCH_SOURCE_DIR "/configs/bench.sim.yaml"});
  std::string power_address;
  std::string imu_address;
  for (int i = 0; i < 4; ++i) {
    const auto line = devsim.read_line(10s);
    ASSERT_TRUE(line) << "devsim printed " << i << " endpoint lines";
    std::istringstream words(*line);
    std::string device;
    std::string protocol;
    std::string address;
    words >> device >> protocol >> address;
    if (device == "power") power_address = address;
    if (device == "imu") {
      EXPECT_EQ(protocol, "socketcand");
      imu_address = address;
    }
  }
  ASSERT_FALSE(imu_address.empty()) << "no `imu socketcand ADDRESS` line";

  asio::io_context io;
  const auto [host, port] = host_port(imu_address);
  devices::can::SocketcandClientOptions options;
  options.host = host;
  options.port = static_cast<std::uint16_t>(port);
  auto client = devices::can::SocketcandClient::connect(io, options);
  devices::SteadyClock clock;
  devices::can::CanImuSource source(*client, {}, 200.0, 100000, clock);
  asio::executor_work_guard<asio::io_context::executor_type> guard(io.get_executor());
  std::thread runner([&] { io.run(); });

  // Unpowered, the IMU is silent; the relay's output 1 (coil 0) powers it.
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(source.stats().decode.frames, 0u);
  const auto [relay_host, relay_port] = host_port(power_address);
  modbus_t* relay = modbus_new_tcp(relay_host.c_str(), relay_port);
  ASSERT_NE(relay, nullptr);
  ASSERT_EQ(modbus_connect(relay), 0);
  ASSERT_EQ(modbus_write_bit(relay, 0, 1), 1);
  modbus_close(relay);
  modbus_free(relay);

  // Real time (time scale 1): within a few seconds the stream is there, from counter 1.
  std::vector<alignment::ImuSample> samples;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (samples.size() < 200 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(50ms);
    source.take(samples);
  }
  io.stop();
  runner.join();
  ASSERT_GE(samples.size(), 200u);
  EXPECT_DOUBLE_EQ(samples.front().t_s, 1.0 / 200.0);
  EXPECT_EQ(source.stats().decode.lost_samples, 0u);
  EXPECT_EQ(source.stats().decode.crc_errors, 0u);
  // At rest on the level table the accelerometers sense gravity on z (mg-level errors).
  EXPECT_NEAR(samples.back().dv.z() * 200.0, 9.79, 0.02);
  const auto r = devsim.finish(SIGTERM);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

}  // namespace
