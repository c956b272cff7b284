// The in-process simulated bench (devices/sim/simulated_bench.hpp) as `bench run` assembles it
// from configs/bench.sim.yaml: a clock step hands its IMU frames to the bench's end of the CAN
// socket pair and reads them there itself, and the Modbus servers' threads run beside the
// thread that steps, the one that waits for their answers.
#include "devices/sim/simulated_bench.hpp"

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include "devices/config/bench_config.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

devices::config::BenchConfig sim_bench() {
  return devices::config::load_bench_config(fs::path(BENCH_SOURCE_DIR) / "configs/bench.sim.yaml");
}

devices::sim::SimulatedImuOptions imu_options(const devices::config::BenchConfig& bench) {
  devices::sim::SimulatedImuOptions o;
  o.rate_hz = bench.imu.rate_hz;
  o.framing = bench.imu.framing;
  return o;
}

TEST(SimulatedBench, HandsEveryFrameOfAStepToTheBenchOnTheSteppingThreadBeforeTheWaitEnds) {
  const devices::config::BenchConfig bench = sim_bench();
  ASSERT_TRUE(bench.imu.framing.fd);  // one frame a sample: the counts below are samples
  devices::sim::SimulatedBench sim(bench, imu_options(bench));
  std::mutex mutex;  // the handler's thread is what is checked: today's code may be any
  std::uint64_t frames = 0;
  std::vector<std::thread::id> handler_threads;
  sim.imu_link().start_receive([&](std::error_code ec, const devices::can::Frame&) {
    const std::lock_guard lock(mutex);
    if (!ec) ++frames;
    handler_threads.push_back(std::this_thread::get_id());
  });
  sim.set_delivery_counter([&] {
    const std::lock_guard lock(mutex);
    return frames;
  });
  sim.world().set_coil(devices::sim::world_config(bench).imu_power_output, true);

  // 2 s at 200 Hz: four steps of 100 frames (the slice), each read before its step returns.
  sim.clock().sleep_for(2s);

  const std::lock_guard lock(mutex);
  EXPECT_EQ(frames, 400U);
  EXPECT_EQ(sim.frames_sent(), 400U);
  EXPECT_EQ(sim.send_errors(), 0U);
  EXPECT_EQ(sim.delivery_timeouts(), 0U);
  ASSERT_EQ(handler_threads.size(), 400U);
  for (const std::thread::id id : handler_threads)
    ASSERT_EQ(id, std::this_thread::get_id());
}

// The threads of this process (other than the caller) whose allowed CPUs are exactly `cpu`.
int threads_kept_on(int cpu) {
  int n = 0;
  for (const auto& task : fs::directory_iterator("/proc/self/task")) {
    if (task.path().filename() == std::to_string(::gettid())) continue;
    std::ifstream status(task.path() / "status");
    for (std::string line; std::getline(status, line);) {
      if (line.starts_with("Cpus_allowed_list:"))
        n += line == "Cpus_allowed_list:\t" + std::to_string(cpu);
    }
  }
  return n;
}

TEST(SimulatedBench, KeepsItsModbusServersOnTheCpuOfTheThreadThatStepsTheClock) {
  cpu_set_t allowed;
  ASSERT_EQ(::pthread_getaffinity_np(::pthread_self(), sizeof allowed, &allowed), 0);
  if (CPU_COUNT(&allowed) < 2) GTEST_SKIP() << "one CPU: every thread shares it anyway";
  int last = -1;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &allowed)) last = c;
  }
  const devices::config::BenchConfig bench = sim_bench();
  devices::sim::SimulatedBench sim(bench, imu_options(bench));
  ASSERT_EQ(threads_kept_on(last), 0);  // nothing is kept anywhere before a step

  // This thread on one CPU, then a step: the three servers (turntable, chamber, relay) follow.
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(last, &one);
  ASSERT_EQ(::pthread_setaffinity_np(::pthread_self(), sizeof one, &one), 0);
  sim.clock().sleep_for(1s);
  const int kept = threads_kept_on(last);
  ::pthread_setaffinity_np(::pthread_self(), sizeof allowed, &allowed);
  EXPECT_EQ(kept, 3);
}

}  // namespace
