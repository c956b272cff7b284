#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>

namespace devices {

/// The one clock every wait of the bench goes through: real devices use SteadyClock, simulated
/// benches a ScaledClock (a fixed speed-up across processes) or a VirtualClock (in-process: time
/// jumps over waits), tests also a ManualClock (time moved by the test).
///
/// Time is a duration since the clock's own epoch (its construction), so clocks of different
/// speeds are interchangeable. Alignment never reads a clock: samples carry the IMU's counter.
class Clock {
 public:
  using duration = std::chrono::nanoseconds;
  using time_point = std::chrono::time_point<Clock, duration>;

  virtual ~Clock() = default;

  /// Time on this clock since its epoch.
  virtual time_point now() const = 0;

  /// Blocks the calling thread until now() >= t.
  virtual void sleep_until(time_point t) = 0;

  /// Blocks for d of this clock's time.
  void sleep_for(duration d) { sleep_until(now() + d); }

  /// This clock's time in seconds since its epoch.
  double seconds() const { return std::chrono::duration<double>(now().time_since_epoch()).count(); }
};

/// Real time: std::chrono::steady_clock since construction.
class SteadyClock final : public Clock {
 public:
  SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}
  time_point now() const override;
  void sleep_until(time_point t) override;

 private:
  std::chrono::steady_clock::time_point epoch_;
};

/// Real time sped up by a fixed factor: one real second is `factor` seconds on this clock.
/// Works across processes (benchd talking to bench devsim) when both use the same factor.
class ScaledClock final : public Clock {
 public:
  /// \throws std::invalid_argument when factor is not positive and finite.
  explicit ScaledClock(double factor);
  time_point now() const override;
  void sleep_until(time_point t) override;
  double factor() const { return factor_; }

 private:
  double factor_;
  std::chrono::steady_clock::time_point epoch_;
};

/// Time that moves only when told to: advance() wakes the sleepers whose time has come (tests
/// that move time themselves while other threads wait on it).
class ManualClock final : public Clock {
 public:
  time_point now() const override;
  void sleep_until(time_point t) override;

  /// Moves the time forward by d (never back).
  void advance(duration d);

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  time_point now_{};
};

/// Virtual time for a simulated bench in the bench's own process: time moves only while the
/// bench waits, and then without real waiting, through a simulation that runs up to each new
/// time before the wait returns. So hours of soaks cost nothing, and a powered IMU runs as fast
/// as its consumer keeps up, never faster: the simulation's step returns only once what it
/// produced has been delivered.
///
/// One thread (the bench's) waits on it; any thread may read now(). With a positive
/// `max_speed`, the clock also never runs faster than that many seconds per real second
/// (`bench run --time-scale`): a pace for watching, which changes no result.
class VirtualClock final : public Clock {
 public:
  /// Runs the simulation from `from` towards `to` and returns the time it reached, which must
  /// be in (from, to]: a simulation with a powered IMU steps in slices its transport can hold.
  using Step = std::function<time_point(time_point from, time_point to)>;

  /// \throws std::invalid_argument when max_speed is negative or not finite (0: unpaced).
  explicit VirtualClock(double max_speed = 0.0);
  time_point now() const override;
  void sleep_until(time_point t) override;

  /// The simulation the clock runs on every wait (none: time jumps at once).
  void set_step(Step step);

 private:
  std::atomic<duration::rep> now_{0};
  std::mutex sleep_mutex_;  // one waiter at a time, and set_step() against it
  Step step_;
  double max_speed_;
  std::chrono::steady_clock::time_point epoch_;
};

}  // namespace devices
