// The whole IMU frame path on a userspace CAN transport: the simulated IMU frames its samples
// and sends them over an in-host SOCK_SEQPACKET pair (the records of a raw CAN socket); the
// reader records, decodes and queues them. The same code reads a SocketCAN bus.
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "alignment/fine_alignment.hpp"
#include "devices/can/can_imu_source.hpp"
#include "devices/can/imu_log.hpp"
#include "devices/can/seqpacket_transport.hpp"
#include "devices/can/socketcand_server.hpp"
#include "devices/sim/can_imu.hpp"
#include "tests/alignment/simulated_recording.hpp"

namespace {

using alignment::deg;

const alignment::Site site{bench_test::paper_latitude, 0.0};
constexpr double rate_hz = 200.0;

/// A world at rest: a fixed attitude, still air, a power switch.
class StillWorld final : public devices::sim::ImuEnvironment {
 public:
  explicit StillWorld(const alignment::Euler& attitude) : attitude_(attitude) {}
  alignment::Euler table_angles() const override { return attitude_; }
  double air_temp_c() const override { return 20.0; }
  bool imu_powered() const override { return powered; }
  std::atomic<bool> powered{true};

 private:
  alignment::Euler attitude_;
};

class ImuFramePath : public ::testing::TestWithParam<bool> {
 protected:
  void SetUp() override {
    framing_.fd = GetParam();
    pair_ = devices::can::SeqpacketTransport::make_pair(tx_io_, rx_io_);
    rx_thread_ = std::thread([this] { rx_io_.run(); });
  }
  void TearDown() override {
    rx_io_.stop();
    rx_thread_.join();
  }

  /// Runs the IMU to t_s in steps of 50 ms of IMU time (at most 40 frames, well inside the
  /// pair's ~280 records of buffer), waiting each time until the reader has seen them all.
  void run_until(devices::sim::SimulatedCanImu& imu, devices::can::CanImuSource& source,
                 double t_s) {
    const auto steps = std::lround((t_s - now_) / 0.05);
    const double start = now_;
    for (long k = 1; k <= steps; ++k) {
      const double t = start + 0.05 * static_cast<double>(k);
      imu.advance_to(t);
      now_ = t;
      const std::uint64_t sent = sent_frames(imu);
      // Bounded wait for the reader thread: 10 s of real time for 40 frames is a dead reader.
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (source.stats().decode.frames + source.stats().decode.unknown_ids < sent &&
             std::chrono::steady_clock::now() < deadline) {
        std::this_thread::yield();
      }
    }
  }

  devices::sim::FrameSink sink() {
    return [this](const devices::can::Frame& f) { return pair_.a->send(f); };
  }

  std::uint64_t sent_frames(const devices::sim::SimulatedCanImu& imu) {
    return sent_base_ + imu.frames_sent();
  }

  devices::can::ImuFraming framing_;
  asio::io_context tx_io_;
  asio::io_context rx_io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_{rx_io_.get_executor()};
  devices::can::SeqpacketTransport::Pair pair_;
  std::thread rx_thread_;
  devices::ManualClock clock_;
  double now_ = 0.0;
  std::uint64_t sent_base_ = 0;
};

TEST_P(ImuFramePath, DeliversTheSamplesThatAlignLikeTheModelsOwn) {
  const alignment::Euler truth{77.7 * deg, 0.5 * deg, -1.0 * deg};
  StillWorld world(truth);
  devices::sim::SimulatedCanImu imu(devices::sim::ImuErrorModel{}, site, rate_hz, 17, world, sink(),
                                    framing_);
  devices::can::CanImuSource source(*pair_.b, framing_, rate_hz, 100000, clock_);
  // One file per framing: ctest runs the two in parallel.
  const auto log = std::filesystem::path(::testing::TempDir()) /
                   (GetParam() ? "frame_path_fd.log" : "frame_path_classic.log");
  source.start_recording(log);
  run_until(imu, source, 300.0);
  source.stop_recording();
  std::vector<alignment::ImuSample> samples;
  source.take(samples);
  ASSERT_EQ(samples.size(), 60000u);
  EXPECT_EQ(imu.send_errors(), 0u);
  const auto stats = source.stats();
  EXPECT_EQ(stats.decode.lost_samples, 0u);
  EXPECT_EQ(stats.queue_overflows, 0u);
  EXPECT_EQ(stats.recorded_frames, imu.frames_sent());

  // The same seed straight from the model: the frame path adds only the quantisation.
  devices::sim::ImuModel model(devices::sim::ImuErrorModel{}, site, rate_hz, 17, 20.0);
  model.set_power(true);
  const auto direct = bench_test::record_at_rest(model, truth, 300.0);
  const auto a = alignment::align(samples, site);
  const auto b = alignment::align(direct, site);
  ASSERT_EQ(a.status, alignment::Status::ok);
  // Quantisation with carried rounding: ~1e-8 rad of heading (docs/can-protocol.md).
  EXPECT_NEAR(a.attitude.heading, b.attitude.heading, 1e-6 * deg);
  EXPECT_DOUBLE_EQ(samples.back().t_s, 300.0);

  // The recording replays through the same decoder to the very same samples.
  const auto replay = devices::can::read_imu_log(log, framing_, rate_hz);
  std::filesystem::remove(log);
  ASSERT_EQ(replay.samples.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); i += 997) {
    ASSERT_EQ(replay.samples[i].dtheta, samples[i].dtheta);
    ASSERT_EQ(replay.samples[i].dv, samples[i].dv);
    ASSERT_EQ(replay.samples[i].t_s, samples[i].t_s);
  }
}

TEST_P(ImuFramePath, CountsTheInjectedFaultsExactlyThroughTheTransport) {
  StillWorld world({10.0 * deg, 0.0, 0.0});
  devices::sim::SimulatedCanImu imu(devices::sim::ImuErrorModel{}, site, rate_hz, 5, world, sink(),
                                    framing_);
  devices::can::CanImuSource source(*pair_.b, framing_, rate_hz, 100000, clock_);
  run_until(imu, source, 1.0);  // a clean start: the decoder knows the counter from sample 1
  imu.set_fault_rates({0.01, 0.01, 0.01, 0.01});
  run_until(imu, source, 60.0);
  imu.go_silent(2.0);  // bus-off: 400 samples made, none sent
  run_until(imu, source, 80.0);
  imu.set_fault_rates({});
  run_until(imu, source, 81.0);  // clean samples after the last fault show its consequences
  const auto& in = imu.injected();
  const auto n = source.stats().decode;
  EXPECT_EQ(imu.silenced_samples(), 400u);
  EXPECT_EQ(n.crc_errors, in.flipped);
  EXPECT_EQ(n.duplicates, in.duplicated);
  EXPECT_EQ(n.out_of_order, in.reordered);
  const std::uint64_t lost_to_faults =
      GetParam() ? in.dropped + in.flipped + in.reordered : in.dropped + in.flipped;
  EXPECT_EQ(n.incomplete_samples, GetParam() ? 0u : in.dropped);
  EXPECT_EQ(n.lost_samples, lost_to_faults + imu.silenced_samples());
  EXPECT_EQ(n.samples + n.lost_samples, 81u * 200u);
}

TEST_P(ImuFramePath, EmitsNothingUnpoweredAndRestartsAtPowerOn) {
  StillWorld world({0.0, 0.0, 0.0});
  world.powered = false;
  devices::sim::SimulatedCanImu imu(devices::sim::ImuErrorModel{}, site, rate_hz, 5, world, sink(),
                                    framing_);
  devices::can::CanImuSource source(*pair_.b, framing_, rate_hz, 100000, clock_);
  run_until(imu, source, 10.0);
  EXPECT_EQ(imu.frames_sent(), 0u);
  world.powered = true;
  source.restart();
  run_until(imu, source, 11.0);
  std::vector<alignment::ImuSample> samples;
  source.take(samples);
  ASSERT_EQ(samples.size(), 200u);
  EXPECT_DOUBLE_EQ(samples.front().t_s, 1.0 / rate_hz);  // the counter starts at power-on
  world.powered = false;
  run_until(imu, source, 12.0);
  world.powered = true;
  source.restart();
  run_until(imu, source, 12.5);
  samples.clear();
  source.take(samples);
  ASSERT_EQ(samples.size(), 100u);
  EXPECT_DOUBLE_EQ(samples.front().t_s, 1.0 / rate_hz);
  EXPECT_EQ(source.stats().decode.out_of_order, 0u);
}

TEST(SimulatedImuOverSocketcand, PythonCanReceivesItsFramesAndTheyDecodeToTheSameSamples) {
  if (std::system(PYTHON3 " -c 'import can' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "python-can is not installed for " << PYTHON3 << " (Debian python3-can)";
  }
  asio::io_context io;
  auto server = devices::can::SocketcandServer::open(io, {});
  asio::executor_work_guard<asio::io_context::executor_type> guard(io.get_executor());
  std::thread runner([&] { io.run(); });

  // One second of the simulated IMU (200 samples, 800 classic frames) through the server; the
  // same frames decoded here are what python-can must reproduce.
  StillWorld world({45.0 * deg, 0.0, 0.0});
  devices::can::ImuFraming framing;  // classic: socketcand carries no CAN FD
  devices::can::ImuDecoder ours(framing, rate_hz);
  std::vector<devices::can::DecodedSample> expected;
  devices::sim::SimulatedCanImu imu(
      devices::sim::ImuErrorModel{}, site, rate_hz, 3, world,
      [&](const devices::can::Frame& f) {
        if (auto d = ours.feed(f)) expected.push_back(*d);
        return server->broadcast(f);
      },
      framing);
  constexpr int frames = 800;
  const std::string command = std::string(PYTHON3) + " " + BENCH_SOURCE_DIR +
                              "/tests/devices/can/socketcand_python_client.py 127.0.0.1 " +
                              std::to_string(server->port()) + " " + std::to_string(frames) + " 30";
  FILE* python = ::popen(command.c_str(), "r");
  ASSERT_NE(python, nullptr);
  auto read_line = [python] {
    std::string line;
    char buffer[65536];
    while (std::fgets(buffer, sizeof(buffer), python) != nullptr) {
      line += buffer;
      if (line.back() == '\n') break;
    }
    return line;
  };
  ASSERT_EQ(read_line(), "ready\n");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (server->streaming_clients() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(server->streaming_clients(), 1u);
  // Paced at the IMU's own rate (4 frames every 5 ms): python-can's reader loses messages in
  // bursts (build-facts), so this is pacing for a third-party reader, not a wait for a result.
  for (int k = 1; k <= 200; ++k) {
    imu.advance_to(k / rate_hz);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string result = read_line();
  ASSERT_EQ(::pclose(python), 0) << result;
  io.stop();
  runner.join();

  const auto json = nlohmann::json::parse(result);
  ASSERT_TRUE(json.contains("frames")) << result;
  devices::can::ImuDecoder theirs(framing, rate_hz);
  std::vector<devices::can::DecodedSample> got;
  for (const auto& item : json["frames"]) {
    devices::can::Frame f;
    f.raw.can_id = item[0].get<canid_t>();
    const auto hex = item[1].get<std::string>();
    f.raw.len = static_cast<std::uint8_t>(hex.size() / 2);
    for (std::size_t i = 0; i < f.raw.len; ++i) {
      f.raw.data[i] = static_cast<std::uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
    }
    if (auto d = theirs.feed(f)) got.push_back(*d);
  }
  ASSERT_EQ(expected.size(), 200u);
  ASSERT_EQ(got.size(), expected.size()) << "python-can received " << json["frames"].size();
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].counter, expected[i].counter);
    ASSERT_EQ(got[i].sample.dtheta, expected[i].sample.dtheta);
    ASSERT_EQ(got[i].sample.dv, expected[i].sample.dv);
    ASSERT_EQ(got[i].sample.temp_c, expected[i].sample.temp_c);
  }
  EXPECT_EQ(theirs.counts().crc_errors, 0u);
}

INSTANTIATE_TEST_SUITE_P(ClassicAndFd, ImuFramePath, ::testing::Values(false, true),
                         [](const auto& p) { return p.param ? "Fd" : "Classic"; });

}  // namespace
