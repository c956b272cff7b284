#include "devices/clock.hpp"

#include <atomic>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace {

using namespace std::chrono_literals;

TEST(ManualClock, SleepersWakeOnlyWhenTheTimeIsAdvancedPastTheirDeadline) {
  devices::ManualClock clock;
  std::atomic<bool> woke{false};
  std::thread sleeper([&] {
    clock.sleep_until(devices::Clock::time_point(10s));  // absolute: no race with advance()
    woke = true;
  });
  clock.advance(4s);
  clock.advance(4s);
  std::this_thread::sleep_for(10ms);  // give the sleeper every chance to wake too early
  EXPECT_FALSE(woke);                 // 8 s < 10 s
  clock.advance(4s);
  sleeper.join();
  EXPECT_TRUE(woke);
  EXPECT_GE(clock.now().time_since_epoch(), 10s);
}

TEST(VirtualClock, JumpsOverSleeps) {
  devices::VirtualClock clock;
  const auto real_start = std::chrono::steady_clock::now();
  clock.sleep_for(3600s);
  EXPECT_EQ(clock.now().time_since_epoch(), 3600s);
  EXPECT_DOUBLE_EQ(clock.seconds(), 3600.0);
  clock.sleep_until(devices::Clock::time_point(5s));  // in the past: returns, never goes back
  EXPECT_EQ(clock.now().time_since_epoch(), 3600s);
  EXPECT_LT(std::chrono::steady_clock::now() - real_start, 1s);  // an hour without waiting
}

TEST(VirtualClock, RunsTheSimulationStepByStepUpToEveryWaitsEnd) {
  devices::VirtualClock clock;
  std::vector<std::pair<double, double>> steps;
  clock.set_step([&](devices::Clock::time_point from, devices::Clock::time_point to) {
    // A simulation that moves at most 0.25 s per step, as a powered IMU does in slices.
    const auto next = std::min(to, from + 250ms);
    steps.emplace_back(std::chrono::duration<double>(from.time_since_epoch()).count(),
                       std::chrono::duration<double>(next.time_since_epoch()).count());
    EXPECT_EQ(clock.now(), from);  // the clock shows the old time while the step runs
    return next;
  });
  clock.sleep_for(1s);
  const std::vector<std::pair<double, double>> expected{
      {0.0, 0.25}, {0.25, 0.5}, {0.5, 0.75}, {0.75, 1.0}};
  EXPECT_EQ(steps, expected);
  EXPECT_EQ(clock.now().time_since_epoch(), 1s);
}

TEST(VirtualClock, AStepThatGoesNowhereCannotStallAWait) {
  devices::VirtualClock clock;
  clock.set_step([](devices::Clock::time_point from, devices::Clock::time_point) { return from; });
  clock.sleep_for(10s);
  EXPECT_EQ(clock.now().time_since_epoch(), 10s);
}

TEST(VirtualClock, AMaximumSpeedPacesItInRealTime) {
  devices::VirtualClock clock(1000.0);  // 1000 simulated seconds per real second
  const auto real_start = std::chrono::steady_clock::now();
  clock.sleep_for(50s);
  EXPECT_GE(std::chrono::steady_clock::now() - real_start, 50ms);
  EXPECT_THROW(devices::VirtualClock(-1.0), std::invalid_argument);
}

TEST(ScaledClock, RunsFasterThanRealTimeByItsFactor) {
  devices::ScaledClock clock(1000.0);
  const auto real_start = std::chrono::steady_clock::now();
  clock.sleep_for(20s);  // 20 ms of real time
  const auto real = std::chrono::steady_clock::now() - real_start;
  EXPECT_GE(clock.now().time_since_epoch(), 20s);
  // The sleep is real; only a gross error (a factor applied the wrong way: 20000 s) would fail
  // this bound, not a busy machine.
  EXPECT_LT(real, 5s);
  EXPECT_THROW(devices::ScaledClock(0.0), std::invalid_argument);
}

}  // namespace
