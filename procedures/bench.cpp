#include "procedures/bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "alignment/attitude.hpp"
#include "alignment/units.hpp"
#include "devices/status.hpp"
#include "procedures/trial.hpp"

namespace procedures {
namespace {

// How often a waiting bench drains the IMU and reads the turntable (bench clock): below half the
// turntable's watchdog (2 s on the shipped benches), and 100 samples of queue at 200 Hz.
constexpr double monitor_interval_s = 0.5;

// The monitor log's interval (bench clock): a 12 h calibration is 720 records.
constexpr double log_interval_s = 60.0;

// How often it reads the chamber: its air changes over minutes, and a 4 h soak then costs 1440
// requests instead of 28,800.
constexpr double chamber_watch_s = 10.0;

devices::Clock::duration bench_seconds(double s) {
  return std::chrono::duration_cast<devices::Clock::duration>(std::chrono::duration<double>(s));
}

double seconds(devices::Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// The accelerometer error of `samples` IMU samples whose velocity increments sum to `dv_sum`:
// their mean specific force (each increment spans one sample interval) less `rest`, what the
// IMU senses at rest [m/s^2]; NaN without samples.
Eigen::Vector3d accel_error(const Eigen::Vector3d& dv_sum, std::uint64_t samples, double rate_hz,
                            const Eigen::Vector3d& rest) {
  if (samples == 0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double span_s = static_cast<double>(samples) / rate_hz;
  return dv_sum / span_s - rest;
}

}  // namespace

Bench::Bench(const BenchSetup& config, devices::Clock& clock, devices::Turntable* turntable,
             devices::Chamber* chamber, devices::PowerSwitch* power, devices::ImuSource& imu)
    : config_(config),
      clock_(clock),
      turntable_(turntable),
      chamber_(chamber),
      power_(power),
      imu_(imu) {}

void Bench::start() {
  if (turntable_ != nullptr && turntable_->lifecycle() != devices::Lifecycle::active) {
    connect_turntable();
    turntable_->activate();
  }
  start_chamber();
  start_power();
}

void Bench::connect_turntable() {
  if (turntable_->lifecycle() != devices::Lifecycle::connected &&
      turntable_->lifecycle() != devices::Lifecycle::active) {
    turntable_->connect();
  }
}

void Bench::start_chamber() {
  if (chamber_ != nullptr && chamber_->lifecycle() != devices::Lifecycle::active) {
    if (chamber_->lifecycle() != devices::Lifecycle::connected) chamber_->connect();
    chamber_->activate();
  }
}

void Bench::start_power() {
  if (power_ != nullptr && power_->lifecycle() != devices::Lifecycle::active) {
    if (power_->lifecycle() != devices::Lifecycle::connected) power_->connect();
    power_->activate();
    const bool on = power_->read().feedback_on;
    // At the first start, or when a reconnect finds the power other than it was left, what came
    // before is not known: the history starts again with the state seen now.
    if (!std::isfinite(power_since_s_) || on != imu_on_) {
      intervals_.intervals_s.clear();
      power_on_history_.intervals_s.clear();
      power_since_s_ = now_s();
    }
    imu_on_ = on;
  }
}

void Bench::safe_stop() noexcept {
  if (turntable_ != nullptr) turntable_->safe_stop();
  if (chamber_ != nullptr) chamber_->safe_stop();
  if (power_ != nullptr) power_->safe_stop();
}

std::size_t Bench::probe() {
  // Each device on its own, so that one that is down does not hide the others' state; the
  // turntable is only connected (not switched on): it stays stopped until the next move.
  std::optional<devices::DeviceError> fault;
  const auto probe_one = [&fault](const auto& op) {
    try {
      op();
    } catch (const devices::DeviceError& e) {
      if (!fault) fault = e;
    }
  };
  if (turntable_ != nullptr) {
    // An axis fault (its watchdog, while the bench waited on another device) is reset when
    // the step starts again; one that stays fails that start, and suspends again.
    probe_one([this] {
      connect_turntable();
      turntable_state_ = turntable_->read();
    });
  }
  if (chamber_ != nullptr) {
    probe_one([this] {
      start_chamber();
      chamber_state_ = chamber_->read();
      chamber_read_s_ = now_s();
    });
  }
  if (power_ != nullptr) {
    probe_one([this] {
      start_power();
      power_->read();
    });
  }
  buffer_.clear();
  const std::size_t samples = imu_.take(buffer_);
  if (fault) throw *fault;
  return samples;
}

BenchReadings Bench::readings() const {
  BenchReadings r;
  r.turntable = turntable_state_;
  r.chamber = chamber_state_;
  if (turntable_ != nullptr) r.turntable_lifecycle = turntable_->lifecycle();
  if (chamber_ != nullptr) r.chamber_lifecycle = chamber_->lifecycle();
  if (power_ != nullptr) r.power_lifecycle = power_->lifecycle();
  r.imu_powered = imu_on_;
  r.imu_temp_c = last_temp_c_;
  r.imu = imu_.stats();
  r.bench_time_s = now_s();
  r.recording = static_cast<bool>(sink_);
  r.window_accel_error_mps2 = window_accel_error_;
  return r;
}

void Bench::set_sink(SampleSink sink) {
  sink_ = std::move(sink);
  window_accel_error_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

void Bench::set_monitor(std::function<void()> monitor) {
  monitor_ = std::move(monitor);
}

void Bench::set_log(std::function<void(const MonitorRecord&)> log) {
  log_ = std::move(log);
  log_start_s_ = std::numeric_limits<double>::quiet_NaN();
}

void Bench::pump() {
  buffer_.clear();
  imu_.take(buffer_);
  if (!buffer_.empty()) {
    if (awaiting_first_sample_) {
      power_on_temp_c_ = buffer_.front().temp_c;
      awaiting_first_sample_ = false;
    }
    delivered_ += buffer_.size();
    last_temp_c_ = buffer_.back().temp_c;
    if (sink_) sink_(buffer_);
  }
  if (turntable_ != nullptr && turntable_->lifecycle() == devices::Lifecycle::active) {
    turntable_state_ = turntable_->read();
  }
  if (chamber_ != nullptr && (!chamber_state_ || now_s() - chamber_read_s_ >= chamber_watch_s)) {
    chamber_state_ = chamber_->read();
    chamber_read_s_ = now_s();
  }
  window_accel_error_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // A resting turntable is not read (nor read here): its last reading still says where it is.
  if (sink_ && turntable_state_) {
    Eigen::Vector3d dv_sum = Eigen::Vector3d::Zero();
    for (const alignment::ImuSample& s : buffer_)
      dv_sum += s.dv;
    window_accel_error_ =
        accel_error(dv_sum, buffer_.size(), config_.imu.rate_hz, rest_specific_force_b());
  }
  if (log_) log(buffer_);
  if (monitor_) monitor_();
}

void Bench::log(std::span<const alignment::ImuSample> samples) {
  for (const alignment::ImuSample& s : samples) {
    log_temp_sum_ += s.temp_c;
    log_dv_sum_ += s.dv;
  }
  log_samples_ += samples.size();
  const double now = now_s();
  if (std::isnan(log_start_s_)) log_start_s_ = now;
  if (now - log_start_s_ < log_interval_s) return;

  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  MonitorRecord record;
  record.bench_time_s = now;
  record.chamber_air_c = chamber_state_ ? chamber_state_->air_temp_c : nan;
  const double n = static_cast<double>(log_samples_);
  record.imu_temp_c = log_samples_ > 0 ? log_temp_sum_ / n : nan;
  record.samples = log_samples_;
  // A resting turntable is not read; its last reading still says where it is.
  if (turntable_state_) {
    const Eigen::Vector3d error =
        accel_error(log_dv_sum_, log_samples_, config_.imu.rate_hz, rest_specific_force_b());
    for (std::size_t i = 0; i < 3; ++i) {
      record.accel_error_mps2[i] = error[static_cast<Eigen::Index>(i)];
      record.position_deg[i] = turntable_state_->axes[i].angle_rad / alignment::deg;
    }
  } else {
    for (std::size_t i = 0; i < 3; ++i)
      record.accel_error_mps2[i] = record.position_deg[i] = nan;
  }
  log_start_s_ = now;
  log_temp_sum_ = 0.0;
  log_samples_ = 0;
  log_dv_sum_.setZero();
  log_(record);
}

void Bench::hold(double seconds_to_wait) {
  const devices::Clock::time_point end = clock_.now() + bench_seconds(seconds_to_wait);
  const devices::Clock::duration step = bench_seconds(monitor_interval_s);
  for (devices::Clock::time_point t = clock_.now(); t < end; t = clock_.now()) {
    clock_.sleep_until(std::min(end, t + step));
    pump();
  }
}

void Bench::await(devices::Status status, double timeout_s, const std::string& what) {
  const devices::Clock::time_point deadline = clock_.now() + bench_seconds(timeout_s);
  const devices::Clock::duration step = bench_seconds(monitor_interval_s);
  while (!status.done()) {
    if (clock_.now() >= deadline) {
      throw devices::DeviceError(devices::StatusErrc::timed_out, what,
                                 what + ": not done within " + std::to_string(timeout_s) + " s");
    }
    clock_.sleep_for(step);
    pump();
  }
  if (status.error()) {
    throw devices::DeviceError(status.error(), what, what + " failed");
  }
}

void Bench::set_chamber(double set_point_c, bool wait_stable) {
  if (chamber_ == nullptr) return;
  const double distance = std::abs(set_point_c - chamber_->read().air_temp_c);
  const devices::ChamberLimits& limits = config_.chamber_limits;
  devices::Status status = chamber_->set_point(set_point_c);
  if (!wait_stable) return;
  // The ramp limit is the fastest the controller may go; a real chamber may be slower near its
  // ends, so the wait allows twice the ramp time plus an hour before calling it a fault.
  const double ramp_s = distance / (limits.max_ramp_c_per_min / 60.0);
  await(std::move(status), 2.0 * ramp_s + seconds(limits.stable_time) + 3600.0,
        "chamber: reaching " + std::to_string(set_point_c) + " C");
}

void Bench::move_to(const Position& position) {
  if (turntable_ == nullptr) return;
  if (turntable_->lifecycle() != devices::Lifecycle::active) turntable_->activate();
  const devices::AxisValues target{position.outer_rad, position.middle_rad, position.inner_rad};
  const devices::TurntableState from = turntable_->read();
  // Each axis' move at its rate and acceleration limits (a trapezoid, or a triangle when it is
  // too short to reach the rate), plus its settle time: the wait allows twice the slowest axis
  // and a minute.
  double slowest = 0.0;
  for (std::size_t i = 0; i < config_.turntable_limits.axes.size(); ++i) {
    const devices::AxisLimits& axis = config_.turntable_limits.axes[i];
    double distance = std::abs(target[i] - from.axes[i].angle_rad);
    if (axis.continuous)
      distance = std::abs(alignment::wrap_pi(target[i] - from.axes[i].angle_rad));
    const double ramp = axis.max_rate * axis.max_rate / axis.max_accel;  // accelerate and brake
    const double move = distance >= ramp ? distance / axis.max_rate + axis.max_rate / axis.max_accel
                                         : 2.0 * std::sqrt(distance / axis.max_accel);
    slowest = std::max(slowest, move + seconds(axis.settle_time));
  }
  await(turntable_->move_to(target), 2.0 * slowest + 60.0, "turntable: moving");
  turntable_state_ = turntable_->read();
}

void Bench::run_outer_rate(double rate) {
  if (turntable_ == nullptr) return;
  if (turntable_->lifecycle() != devices::Lifecycle::active) turntable_->activate();
  const devices::AxisLimits& axis = config_.turntable_limits.axes[0];
  // The ramp from rest or from the opposite rate, twice over, and a minute.
  const double ramp = 2.0 * std::abs(rate) / axis.max_accel;
  await(turntable_->run_rate(devices::Axis::outer, rate), 2.0 * ramp + 60.0,
        "turntable: running the outer axis at rate");
  turntable_state_ = turntable_->read();
}

void Bench::stop_outer() {
  if (turntable_ == nullptr) return;
  const devices::AxisLimits& axis = config_.turntable_limits.axes[0];
  await(turntable_->stop(devices::Axis::outer), 2.0 * axis.max_rate / axis.max_accel + 60.0,
        "turntable: stopping the outer axis");
  turntable_state_ = turntable_->read();
}

void Bench::rest_turntable() {
  if (turntable_ != nullptr && turntable_->lifecycle() == devices::Lifecycle::active) {
    turntable_->deactivate();
  }
}

void Bench::set_imu_power(bool on) {
  if (power_ == nullptr) return;
  // The stream restarts before the power comes on, so that no sample of the new power-on meets
  // the decoder's state of the last one.
  if (on && !imu_on_) {
    imu_.restart();
    power_on_temp_c_ = std::numeric_limits<double>::quiet_NaN();
    awaiting_first_sample_ = true;
  }
  await(power_->set(on), 10.0, on ? "power: switching the IMU on" : "power: switching the IMU off");
  if (on != imu_on_) {
    // The interval that ends now, signed by its state; a long history keeps its recent part,
    // which is all that is left of the state before it.
    constexpr std::size_t kept = 64;
    const double now = now_s();
    const double lasted = now - power_since_s_;
    if (std::isfinite(lasted)) {
      std::vector<double>& v = intervals_.intervals_s;
      v.push_back(imu_on_ ? lasted : -lasted);
      if (v.size() > kept) v.erase(v.begin(), v.end() - static_cast<std::ptrdiff_t>(kept));
    }
    power_since_s_ = now;
    if (on) power_on_history_ = intervals_;
  }
  imu_on_ = on;
}

void Bench::collect(std::size_t count, double stall_s) {
  delivered_ = 0;
  double last_progress_s = now_s();
  std::size_t last_count = 0;
  while (delivered_ < count) {
    clock_.sleep_for(bench_seconds(monitor_interval_s));
    pump();
    if (delivered_ != last_count) {
      last_count = delivered_;
      last_progress_s = now_s();
    } else if (now_s() - last_progress_s > stall_s) {
      throw ImuStreamError("imu: no sample for " + std::to_string(stall_s) + " s (" +
                           std::to_string(delivered_) + " of " + std::to_string(count) +
                           " received)");
    }
  }
}

devices::TurntableState Bench::turntable_state() {
  if (!turntable_state_ && turntable_ != nullptr) turntable_state_ = turntable_->read();
  return turntable_state_.value_or(devices::TurntableState{});
}

Eigen::Vector3d Bench::rest_specific_force_b() {
  return alignment::rest_input(alignment::dcm_from_euler(attitude_of(turntable_state())), site())
      .specific_force_b;
}

double Bench::chamber_air_c() {
  if (chamber_ == nullptr) return std::nan("");
  chamber_state_ = chamber_->read();
  chamber_read_s_ = now_s();
  return chamber_state_->air_temp_c;
}

Recording::Recording(Bench& bench, const std::filesystem::path& file, Bench::SampleSink sink)
    : bench_(bench) {
  bench_.imu().start_recording(file);
  bench_.set_sink(std::move(sink));
}

Recording::~Recording() {
  if (finished_) return;
  bench_.set_sink({});
  try {
    bench_.imu().stop_recording();
  } catch (const std::exception&) {
    // Already unwinding from the error that matters; the log's own error cannot be reported.
  }
}

void Recording::finish() {
  finished_ = true;
  bench_.set_sink({});
  bench_.imu().stop_recording();
}

}  // namespace procedures
