#include "devices/clock.hpp"

#include <cmath>
#include <stdexcept>
#include <thread>
#include <utility>

namespace devices {

Clock::time_point SteadyClock::now() const {
  return time_point(
      std::chrono::duration_cast<duration>(std::chrono::steady_clock::now() - epoch_));
}

void SteadyClock::sleep_until(time_point t) {
  std::this_thread::sleep_until(epoch_ + t.time_since_epoch());
}

ScaledClock::ScaledClock(double factor)
    : factor_(factor), epoch_(std::chrono::steady_clock::now()) {
  if (!(factor > 0.0) || !std::isfinite(factor)) {
    throw std::invalid_argument("ScaledClock: the time scale must be a positive number");
  }
}

Clock::time_point ScaledClock::now() const {
  const std::chrono::duration<double> real = std::chrono::steady_clock::now() - epoch_;
  return time_point(std::chrono::duration_cast<duration>(real * factor_));
}

void ScaledClock::sleep_until(time_point t) {
  const std::chrono::duration<double> scaled = t.time_since_epoch();
  std::this_thread::sleep_until(
      epoch_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(scaled / factor_));
}

Clock::time_point ManualClock::now() const {
  const std::lock_guard lock(mutex_);
  return now_;
}

void ManualClock::sleep_until(time_point t) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return now_ >= t; });
}

void ManualClock::advance(duration d) {
  {
    const std::lock_guard lock(mutex_);
    if (d > duration::zero()) now_ += d;
  }
  changed_.notify_all();
}

VirtualClock::VirtualClock(double max_speed)
    : max_speed_(max_speed), epoch_(std::chrono::steady_clock::now()) {
  if (!(max_speed >= 0.0) || !std::isfinite(max_speed)) {
    throw std::invalid_argument("VirtualClock: the time scale must be a positive number or 0");
  }
}

Clock::time_point VirtualClock::now() const {
  return time_point(duration(now_.load()));
}

void VirtualClock::sleep_until(time_point t) {
  const std::lock_guard lock(sleep_mutex_);
  time_point now = this->now();
  while (now < t) {
    time_point next = step_ ? step_(now, t) : t;
    if (next <= now || next > t) next = t;  // a step that went nowhere may not stall the wait
    if (max_speed_ > 0.0) {
      const std::chrono::duration<double> real = next.time_since_epoch() / max_speed_;
      std::this_thread::sleep_until(
          epoch_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(real));
    }
    now_.store(next.time_since_epoch().count());
    now = next;
  }
}

void VirtualClock::set_step(Step step) {
  const std::lock_guard lock(sleep_mutex_);
  step_ = std::move(step);
}

}  // namespace devices
