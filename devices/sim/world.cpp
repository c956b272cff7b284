#include "devices/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alignment/attitude.hpp"
#include "alignment/units.hpp"

namespace devices::sim {
namespace {

constexpr double axis_step_s = 1e-3;  // servo sub-step: 1/200 of the 5 Hz servo period
constexpr double air_step_s = 0.5;    // thermal sub-step: 1/200 of the air's time constant
using alignment::two_pi;
// Rates below this count as standstill: 1e-6 rad/s is 0.2 deg/h, under any encoder's reach.
constexpr double standstill = 1e-6;
// Error code of an injected fault (CiA 402 leaves FF00-FFFF to the manufacturer).
constexpr std::uint16_t injected_fault_code = 0xFF01;

double approach(double value, double goal, double max_step) {
  return value + std::clamp(goal - value, -max_step, max_step);
}

}  // namespace

World::World(WorldConfig config)
    : config_(config),
      set_point_c_(config.air_initial_c),
      working_sp_c_(config.air_initial_c),
      air_c_(config.air_initial_c),
      coils_(config.relay_outputs, false) {
  if (config_.imu_power_output >= config_.relay_outputs) {
    throw std::invalid_argument("World: the IMU power output is not one of the relay outputs");
  }
  for (Axis& a : axes_) {
    a.v_max = a.limits.max_rate;
    a.a_max = a.limits.max_accel;
  }
}

double World::time_s() const {
  const std::lock_guard lock(mutex_);
  return time_;
}

void World::advance(double dt_s) {
  const std::lock_guard lock(mutex_);
  if (dt_s > 0.0) advance_locked(dt_s);
}

void World::advance_to(double t_s) {
  const std::lock_guard lock(mutex_);
  if (t_s > time_) advance_locked(t_s - time_);
}

void World::advance_locked(double dt) {
  const double end = time_ + dt;
  axis_time_debt_ += dt;
  air_time_debt_ += dt;
  while (axis_time_debt_ >= axis_step_s) {
    const bool idle = std::all_of(axes_.begin(), axes_.end(), [](const Axis& a) {
      return !a.enabled || (a.mode == AxisTruth::Mode::position && a.r == a.target && a.rv == 0.0 &&
                            a.x == a.r && a.xd == 0.0);
    });
    if (idle) {
      // Nothing moves: jump over the remaining servo steps (the in-window times stay valid).
      axis_time_debt_ = std::fmod(axis_time_debt_, axis_step_s);
      break;
    }
    time_ += axis_step_s;
    axis_time_debt_ -= axis_step_s;
    if (watchdog_timeout_ > 0.0 && !watchdog_expired_ &&
        time_ - last_heartbeat_time_ > watchdog_timeout_) {
      watchdog_expired_ = true;
      for (Axis& a : axes_) {
        if (a.enabled) stop_axis(a, a.limits.max_accel);
      }
    }
    for (Axis& a : axes_)
      step_axis(a, axis_step_s);
  }
  time_ = end;
  if (watchdog_timeout_ > 0.0 && time_ - last_heartbeat_time_ > watchdog_timeout_) {
    watchdog_expired_ = true;
  }
  while (air_time_debt_ >= air_step_s) {
    air_time_debt_ -= air_step_s;
    step_air(air_step_s);
  }
}

void World::stop_axis(Axis& a, double accel) {
  if (!a.enabled) return;
  a.mode = AxisTruth::Mode::stopping;
  a.a_max = accel > 0.0 ? std::min(accel, a.limits.max_accel) : a.limits.max_accel;
}

void World::step_axis(Axis& a, double dt) {
  if (!a.enabled) {
    a.xd = a.rv = 0.0;
    a.r = a.x;
    return;
  }
  switch (a.mode) {
    case AxisTruth::Mode::position: {
      const double d = a.target - a.r;
      // Fastest rate from which the axis can still stop at the target: sqrt(2 a |d|).
      const double v_goal =
          std::copysign(std::min(a.v_max, std::sqrt(2.0 * a.a_max * std::fabs(d))), d);
      a.rv = approach(a.rv, v_goal, a.a_max * dt);
      const double step = a.rv * dt;
      if (d == 0.0 || std::fabs(step) >= std::fabs(d)) {
        a.r = a.target;
        a.rv = 0.0;
      } else {
        a.r += step;
      }
      break;
    }
    case AxisTruth::Mode::rate: {
      double goal = a.rate_cmd;
      if (!a.limits.continuous) {
        // Brake ahead of an angle limit so that the axis stops on it, not through it.
        const double braking = a.rv * a.rv / (2.0 * a.a_max) + std::fabs(a.rv) * dt;
        if (a.rv > 0.0 && a.limits.max_rad - a.r <= braking)
          goal = std::min(goal, 0.0), a.limit = true;
        if (a.rv < 0.0 && a.r - a.limits.min_rad <= braking)
          goal = std::max(goal, 0.0), a.limit = true;
      }
      a.rv = approach(a.rv, goal, a.a_max * dt);
      a.r += a.rv * dt;
      if (!a.limits.continuous && (a.r > a.limits.max_rad || a.r < a.limits.min_rad)) {
        a.r = std::clamp(a.r, a.limits.min_rad, a.limits.max_rad);
        a.rv = 0.0;
        a.limit = true;
      }
      break;
    }
    case AxisTruth::Mode::stopping: {
      a.rv = approach(a.rv, 0.0, a.a_max * dt);
      a.r += a.rv * dt;
      if (a.rv == 0.0) {
        a.mode = AxisTruth::Mode::position;  // hold where the reference stopped
        a.target = a.r;
      }
      break;
    }
    case AxisTruth::Mode::off:
      break;
  }
  // Servo: x'' = w^2 (r - x) + 2 zeta w (r' - x'), semi-implicit Euler (stable for w dt << 1).
  const double w = two_pi * config_.servo_frequency_hz;
  const double acc = w * w * (a.r - a.x) + 2.0 * config_.servo_damping * w * (a.rv - a.xd);
  a.xd += acc * dt;
  a.x += a.xd * dt;
  // 1e-12 rad is 2e-7 of the encoder's count: snapping there changes no reading.
  if (a.rv == 0.0 && std::fabs(a.r - a.x) < 1e-12 && std::fabs(a.xd) < 1e-12) {
    a.x = a.r;
    a.xd = 0.0;
  }
  if (a.disable_after_stop && a.mode == AxisTruth::Mode::position && a.rv == 0.0 &&
      std::fabs(a.xd) < standstill) {
    // Stopped (a fault, the interlock, a disable while moving): now the servo may go off.
    a.enabled = false;
    a.mode = AxisTruth::Mode::off;
    a.disable_after_stop = false;
    return;
  }
  if (a.limits.continuous && std::fabs(a.r) > 64.0 * two_pi) {
    // Keep the unwrapped angles small so that doubles keep their resolution.
    const double shift = two_pi * std::floor(a.r / two_pi);
    a.x -= shift, a.r -= shift, a.target -= shift;
  }
  settle_check(a);
}

void World::settle_check(Axis& a) {
  const double q = config_.encoder_resolution_rad;
  const double encoder = std::round(a.x / q) * q;
  double err = a.target - encoder;
  if (a.limits.continuous) err = alignment::wrap_pi(err);
  const bool inside = a.mode == AxisTruth::Mode::position && std::fabs(err) <= a.window;
  if (!inside) {
    a.in_window_since = -1.0;
  } else if (a.in_window_since < 0.0) {
    a.in_window_since = time_;
  }
}

AxisTruth World::truth(const Axis& a) const {
  AxisTruth t;
  const double q = config_.encoder_resolution_rad;
  t.angle_rad = a.limits.continuous ? alignment::wrap_two_pi(a.x) : a.x;
  t.encoder_rad = std::round(a.x / q) * q;
  if (a.limits.continuous) t.encoder_rad = alignment::wrap_two_pi(t.encoder_rad);
  t.rate = a.xd;
  t.target_rad = a.limits.continuous ? alignment::wrap_two_pi(a.target) : a.target;
  t.mode = a.mode;
  t.enabled = a.enabled;
  t.moving = std::fabs(a.xd) > standstill || a.rv != 0.0 ||
             (a.mode == AxisTruth::Mode::position && a.r != a.target);
  // A window time of 0 means "in the window now"; the window is entered at a sub-step time.
  t.in_position =
      a.enabled && a.in_window_since >= 0.0 && time_ - a.in_window_since + 1e-9 >= a.window_time;
  t.at_rate = a.mode == AxisTruth::Mode::rate &&
              std::fabs(a.xd - a.rate_cmd) < 1e-4 * (1.0 + std::fabs(a.rate_cmd));
  t.fault = a.fault;
  t.limit = a.limit;
  t.error_code = a.fault ? injected_fault_code : 0;
  return t;
}

void World::set_axis_limits(std::size_t axis, const AxisSetup& limits) {
  const std::lock_guard lock(mutex_);
  axes_.at(axis).limits = limits;
}

AxisSetup World::axis_limits(std::size_t axis) const {
  const std::lock_guard lock(mutex_);
  return axes_.at(axis).limits;
}

void World::enable_axis(std::size_t axis, bool on) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  if (on) {
    if (a.enabled || a.fault || interlock_open_ || watchdog_expired_) return;
    a.enabled = true;
    a.mode = AxisTruth::Mode::position;
    a.r = a.target = a.x;
    a.rv = 0.0;
    a.disable_after_stop = false;
    return;
  }
  if (!a.enabled) return;
  if (std::fabs(a.xd) > standstill || a.rv != 0.0) {
    stop_axis(a, a.limits.max_accel);
    a.disable_after_stop = true;
  } else {
    a.enabled = false;
    a.mode = AxisTruth::Mode::off;
  }
}

void World::command_position(std::size_t axis, double target_rad, double rate, double accel) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  if (!a.enabled || a.fault || watchdog_expired_ || a.disable_after_stop) return;
  a.limit = false;
  if (a.limits.continuous) {
    a.target = a.r + alignment::wrap_pi(target_rad - a.r);  // the shorter way round
  } else {
    a.target = std::clamp(target_rad, a.limits.min_rad, a.limits.max_rad);
    a.limit = a.target != target_rad;
  }
  a.v_max = rate > 0.0 ? std::min(rate, a.limits.max_rate) : a.limits.max_rate;
  a.a_max = accel > 0.0 ? std::min(accel, a.limits.max_accel) : a.limits.max_accel;
  a.mode = AxisTruth::Mode::position;
  // Already inside the window (a move to where the axis stands): the window time runs from
  // now, as no servo step follows to notice it.
  settle_check(a);
}

void World::command_rate(std::size_t axis, double rate, double accel) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  if (!a.enabled || a.fault || watchdog_expired_ || a.disable_after_stop) return;
  a.rate_cmd = std::clamp(rate, -a.limits.max_rate, a.limits.max_rate);
  a.limit = a.rate_cmd != rate;
  a.a_max = accel > 0.0 ? std::min(accel, a.limits.max_accel) : a.limits.max_accel;
  a.mode = AxisTruth::Mode::rate;
  a.in_window_since = -1.0;
}

void World::command_stop(std::size_t axis, double accel) {
  const std::lock_guard lock(mutex_);
  stop_axis(axes_.at(axis), accel);
}

void World::set_position_window(std::size_t axis, double window_rad, double time_s) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  a.window = window_rad;
  a.window_time = time_s;
  settle_check(a);
}

void World::reset_fault(std::size_t axis) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  if (!a.injected_fault) a.fault = false;
  // A fault reset also acknowledges an expired watchdog, if the heartbeat is back.
  if (watchdog_expired_ && time_ - last_heartbeat_time_ <= watchdog_timeout_) {
    watchdog_expired_ = false;
  }
}

void World::set_axis_fault(std::size_t axis, bool fault) {
  const std::lock_guard lock(mutex_);
  Axis& a = axes_.at(axis);
  a.injected_fault = fault;
  if (!fault) return;  // the fault stays latched until reset_fault()
  a.fault = true;
  if (a.enabled) {
    stop_axis(a, a.limits.max_accel);
    a.disable_after_stop = true;
  }
}

void World::set_interlock_open(bool open) {
  const std::lock_guard lock(mutex_);
  interlock_open_ = open;
  if (!open) return;
  for (Axis& a : axes_) {
    if (!a.enabled) continue;
    stop_axis(a, a.limits.max_accel);
    a.disable_after_stop = true;
  }
}

bool World::interlock_closed() const {
  const std::lock_guard lock(mutex_);
  return !interlock_open_;
}

void World::heartbeat(std::uint16_t value) {
  const std::lock_guard lock(mutex_);
  if (value == last_heartbeat_) return;
  last_heartbeat_ = value;
  last_heartbeat_time_ = time_;
}

void World::set_watchdog_timeout(double timeout_s) {
  const std::lock_guard lock(mutex_);
  watchdog_timeout_ = std::max(0.0, timeout_s);
  last_heartbeat_time_ = time_;
  watchdog_expired_ = false;
}

bool World::watchdog_expired() const {
  const std::lock_guard lock(mutex_);
  return watchdog_expired_;
}

AxisTruth World::axis(std::size_t axis) const {
  const std::lock_guard lock(mutex_);
  return truth(axes_.at(axis));
}

alignment::Euler World::table_angles() const {
  const std::lock_guard lock(mutex_);
  return {axes_[outer_axis].x, axes_[middle_axis].x, axes_[inner_axis].x};
}

Eigen::Matrix3d World::c_bn() const {
  return alignment::dcm_from_euler(table_angles());
}

void World::step_air(double dt) {
  working_sp_c_ = ramp_c_per_s_ > 0.0 ? approach(working_sp_c_, set_point_c_, ramp_c_per_s_ * dt)
                                      : set_point_c_;
  const double w = 1.0 / config_.air_time_constant_s;
  const double acc = w * w * (working_sp_c_ - config_.air_reading_offset_c - air_c_) -
                     2.0 * config_.air_damping * w * air_rate_;
  air_rate_ =
      std::clamp(air_rate_ + acc * dt, -config_.air_max_rate_c_per_s, config_.air_max_rate_c_per_s);
  air_c_ += air_rate_ * dt;
}

void World::set_chamber_control(double set_point_c, double ramp_c_per_s) {
  const std::lock_guard lock(mutex_);
  set_point_c_ = set_point_c;
  ramp_c_per_s_ = std::max(0.0, ramp_c_per_s);
}

double World::air_temp_c() const {
  const std::lock_guard lock(mutex_);
  return air_c_;
}

double World::air_reading_c() const {
  const std::lock_guard lock(mutex_);
  return air_c_ + config_.air_reading_offset_c;
}

double World::working_set_point_c() const {
  const std::lock_guard lock(mutex_);
  return working_sp_c_;
}

double World::chamber_set_point_c() const {
  const std::lock_guard lock(mutex_);
  return set_point_c_;
}

void World::set_coil(std::size_t output, bool on) {
  const std::lock_guard lock(mutex_);
  coils_.at(output) = on;
}

bool World::coil(std::size_t output) const {
  const std::lock_guard lock(mutex_);
  return coils_.at(output);
}

bool World::imu_powered() const {
  const std::lock_guard lock(mutex_);
  return coils_[config_.imu_power_output];
}

}  // namespace devices::sim
