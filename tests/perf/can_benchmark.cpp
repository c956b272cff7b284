// Speed of the CAN transports, through the Transport interface, in frames/s (items_per_second).
// The reference is a saturated 1 Mbit/s classic CAN bus, about 8,000 frames/s: an accelerated
// simulation is CAN-bound only beyond (throughput / 8,000) times real time. Figures and their
// reading: docs/can-transports.md section 7.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <asio/post.hpp>
#include <benchmark/benchmark.h>

#include "devices/can/can_imu_source.hpp"
#include "devices/can/candump_log.hpp"
#include "devices/can/seqpacket_transport.hpp"
#include "devices/can/socketcand_client.hpp"
#include "devices/can/socketcand_server.hpp"
#include "devices/sim/simulated_bench.hpp"

namespace {

using namespace std::chrono_literals;
using devices::can::Frame;

// An IMU-like frame: 8 bytes, classic; with `fd` a 64-byte CAN FD frame (one sample per frame).
Frame make_frame(std::uint32_t i, bool fd) {
  Frame f;
  f.fd = fd;
  f.raw.can_id = 0x100 + (i & 0x7);
  f.raw.len = fd ? 64 : 8;
  for (std::uint8_t k = 0; k < f.raw.len; ++k)
    f.raw.data[k] = static_cast<std::uint8_t>(i + k);
  return f;
}

// Runs an io_context on its own thread until destroyed.
class IoThread {
 public:
  explicit IoThread(asio::io_context& io)
      : io_(io), guard_(asio::make_work_guard(io)), thread_([this] { io_.run(); }) {}
  ~IoThread() {
    guard_.reset();
    io_.stop();
    thread_.join();
  }
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

 private:
  asio::io_context& io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::thread thread_;
};

// A frame counter a producer can wait on.
struct Counter {
  std::mutex mutex;
  std::condition_variable changed;
  std::uint64_t frames = 0;
  std::uint64_t errors = 0;

  void add(std::error_code ec) {
    std::lock_guard lock(mutex);
    ++(ec ? errors : frames);
    changed.notify_all();
  }
  void wait_at_least(std::uint64_t n) {
    std::unique_lock lock(mutex);
    changed.wait(lock, [&] { return frames >= n || errors > 0; });
  }
};

// Writer thread -> reader (this thread, running the reader's io_context) over the socket pair.
// The writer waits for buffer space (wait_send_ready) instead of dropping.
void seqpacket_pair(benchmark::State& state) {
  const bool fd = state.range(0) != 0;
  constexpr std::uint32_t batch = 100'000;
  asio::io_context io;
  auto pair = devices::can::SeqpacketTransport::make_pair(io, io);
  std::uint64_t received = 0;
  std::uint64_t errors = 0;
  pair.b->start_receive([&](std::error_code ec, const Frame& f) {
    ++(ec ? errors : received);
    benchmark::DoNotOptimize(f.raw.data[0]);
  });
  std::uint64_t full = 0;
  std::atomic<bool> writer_failed{false};
  auto guard = asio::make_work_guard(io);
  for (auto _ : state) {
    const std::uint64_t target = received + batch;
    std::thread writer([&] {
      for (std::uint32_t i = 0; i < batch;) {
        const Frame f = make_frame(i, fd);
        if (!pair.a->send(f)) {
          ++i;
        } else {
          ++full;
          if (pair.a->wait_send_ready(5s)) {
            writer_failed = true;
            asio::post(io, [] {});  // wakes the reader's run_one()
            return;
          }
        }
      }
    });
    while (received < target && errors == 0 && !writer_failed)
      io.run_one();
    writer.join();
    if (writer_failed) break;
  }
  if (errors > 0 || writer_failed) state.SkipWithError("receive errors or a stuck writer");
  state.SetItemsProcessed(static_cast<std::int64_t>(received));
  state.counters["buffer_full_per_frame"] =
      static_cast<double>(full) / static_cast<double>(std::max<std::uint64_t>(received, 1));
}
BENCHMARK(seqpacket_pair)
    ->ArgName("fd")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// SocketcandServer::broadcast() -> SocketcandClient over loopback TCP, each on its own
// io_context thread, the producer at most 2048 frames ahead of the client (half the server's
// per-client queue) so nothing is dropped.
void socketcand_broadcast(benchmark::State& state) {
  constexpr std::uint32_t batch = 20'000;
  asio::io_context server_io;
  asio::io_context client_io;
  Counter counter;
  auto server = devices::can::SocketcandServer::open(server_io, {.stream_delay = 0ms});
  std::unique_ptr<devices::can::SocketcandClient> client;
  IoThread server_thread(server_io);
  IoThread client_thread(client_io);
  client = devices::can::SocketcandClient::connect(client_io, {.port = server->port()});
  client->start_receive([&](std::error_code ec, const Frame&) { counter.add(ec); });
  while (server->streaming_clients() == 0)
    std::this_thread::yield();
  std::uint64_t sent = 0;
  for (auto _ : state) {
    for (std::uint32_t i = 0; i < batch; ++i, ++sent) {
      if (sent >= 2048) counter.wait_at_least(sent - 2048);
      Frame f = make_frame(i, false);
      f.timestamp_ns = 1'000'000'000;
      (void)server->broadcast(f);
    }
    counter.wait_at_least(sent);
  }
  if (counter.errors > 0 || server->counters().frames_dropped > 0)
    state.SkipWithError("errors or drops");
  state.SetItemsProcessed(static_cast<std::int64_t>(sent));
}
BENCHMARK(socketcand_broadcast)->Unit(benchmark::kMillisecond)->UseRealTime();

// SocketcandClient::send() -> SocketcandServer's handler, waiting out a full client queue.
void socketcand_client_send(benchmark::State& state) {
  constexpr std::uint32_t batch = 20'000;
  asio::io_context server_io;
  asio::io_context client_io;
  Counter counter;
  auto server = devices::can::SocketcandServer::open(
      server_io, {}, [&](std::error_code ec, const Frame&) { counter.add(ec); });
  std::unique_ptr<devices::can::SocketcandClient> client;
  IoThread server_thread(server_io);
  IoThread client_thread(client_io);
  client = devices::can::SocketcandClient::connect(client_io, {.port = server->port()});
  std::uint64_t sent = 0;
  std::uint64_t full = 0;
  for (auto _ : state) {
    for (std::uint32_t i = 0; i < batch;) {
      if (!client->send(make_frame(i, false))) {
        ++i;
        ++sent;
      } else {
        ++full;
        while (client->queued_frames() > 2048)
          std::this_thread::yield();
      }
    }
    counter.wait_at_least(sent);
  }
  if (counter.errors > 0) state.SkipWithError("malformed sends");
  state.SetItemsProcessed(static_cast<std::int64_t>(sent));
  state.counters["queue_full_per_frame"] =
      static_cast<double>(full) / static_cast<double>(std::max<std::uint64_t>(sent, 1));
}
BENCHMARK(socketcand_client_send)->Unit(benchmark::kMillisecond)->UseRealTime();

// The IMU's stream on the in-process simulated bench as `bench run` carries it: the world and
// the IMU model stepped by the virtual clock 0.5 s at a time (the bench's monitor interval),
// each step's frames sent through the socket pair and read by the bench's CanImuSource
// (decoded, queued, and recorded as a candump log with `record`). Frames/s; the IMU in CAN FD
// framing, one frame a sample, as configs/bench.sim.yaml has it.
void simulated_bench_imu_stream(benchmark::State& state) {
  const bool record = state.range(0) != 0;
  devices::config::BenchConfig bench;
  bench.latitude_rad = 0.5;
  bench.imu.framing.fd = true;
  devices::sim::SimulatedImuOptions imu;
  imu.framing = bench.imu.framing;
  devices::sim::SimulatedBench sim(bench, imu);
  devices::can::CanImuSource source(sim.imu_link(), imu.framing, imu.rate_hz, 1000, sim.clock());
  sim.set_delivery_counter([&] { return source.stats().decode.frames; });
  sim.world().set_coil(devices::sim::world_config(bench).imu_power_output, true);
  const auto log = std::filesystem::temp_directory_path() / "can_benchmark_stream.log";
  if (record) source.start_recording(log);
  std::vector<alignment::ImuSample> samples;
  for (auto _ : state) {
    sim.clock().sleep_for(500ms);
    samples.clear();
    source.take(samples);
  }
  if (record) source.stop_recording();
  std::filesystem::remove(log);
  const devices::ImuStreamStats stats = source.stats();
  if (sim.send_errors() > 0 || sim.delivery_timeouts() > 0 || stats.queue_overflows > 0)
    state.SkipWithError("frames lost");
  state.SetItemsProcessed(static_cast<std::int64_t>(stats.decode.frames));
}
BENCHMARK(simulated_bench_imu_stream)->ArgName("record")->Arg(0)->Arg(1)->UseRealTime();

// CandumpWriter::write() of IMU frames (CAN FD, 32 bytes), lines/s into the page cache.
void candump_write(benchmark::State& state) {
  const auto file = std::filesystem::temp_directory_path() / "can_benchmark_candump.log";
  std::uint64_t lines = 0;
  {
    devices::can::CandumpWriter writer(file);
    Frame f = make_frame(0, true);
    f.raw.len = 32;
    for (auto _ : state) {
      f.timestamp_ns += 5'000'000;
      f.raw.data[0] = static_cast<std::uint8_t>(lines++);
      writer.write(f);
    }
    writer.finish();
  }
  std::filesystem::remove(file);
  state.SetItemsProcessed(static_cast<std::int64_t>(lines));
}
BENCHMARK(candump_write);

}  // namespace

BENCHMARK_MAIN();
