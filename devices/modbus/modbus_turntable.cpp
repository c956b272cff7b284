#include "devices/modbus/modbus_turntable.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <utility>

#include "alignment/units.hpp"
#include "devices/modbus/error.hpp"
#include "devices/modbus/profile_loader.hpp"

namespace devices::modbus {
namespace {

using alignment::two_pi;

double wrap_pi(double a) {
  return std::remainder(a, two_pi);
}
double wrap_two_pi(double a) {
  const double w = std::fmod(std::fmod(a, two_pi) + two_pi, two_pi);
  return w >= two_pi ? 0.0 : w;
}

// SI value of a raw count, for mixing raw values (modes, control words) into one write.
double si(const Register& reg, std::int64_t raw) {
  return static_cast<double>(raw) * reg.factor();
}

std::string deg(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", alignment::degrees(rad));
  return buf;
}

// Why the bench's limits for an axis are beyond its controller's, or empty if they are not.
std::string limit_mismatch(std::string_view axis, const AxisLimits& b, const AxisLimits& c) {
  const std::string key = "limits.turntable." + std::string(axis);
  const std::string reg = std::string(axis) + ".";
  if (b.continuous && !c.continuous) {
    return key + ".continuous is true but the controller's axis is not (" + reg + "axis_flags)";
  }
  if (!b.continuous && !c.continuous && (b.min_rad < c.min_rad || b.max_rad > c.max_rad)) {
    return key + " [" + deg(b.min_rad) + ", " + deg(b.max_rad) +
           "] deg is wider than the controller's [" + deg(c.min_rad) + ", " + deg(c.max_rad) +
           "] deg (" + reg + "min_position, max_position)";
  }
  if (b.max_rate > c.max_rate) {
    return key + ".max_rate_dps " + deg(b.max_rate) + " is beyond the controller's " +
           deg(c.max_rate) + " deg/s (" + reg + "max_velocity)";
  }
  if (b.max_accel > c.max_accel) {
    return key + ".max_accel_dps2 " + deg(b.max_accel) + " is beyond the controller's " +
           deg(c.max_accel) + " deg/s^2 (" + reg + "max_acceleration)";
  }
  return {};
}

AxisState::Mode mode_of(std::string_view symbol) {
  if (symbol == "off") return AxisState::Mode::off;
  if (symbol == "position") return AxisState::Mode::position;
  if (symbol == "rate") return AxisState::Mode::rate;
  if (symbol == "abort") return AxisState::Mode::abort;
  return AxisState::Mode::unknown;
}

}  // namespace

ModbusTurntable::ModbusTurntable(std::string name, const RegisterMap& map, const Endpoint& endpoint,
                                 const DriverOptions& options, const TurntableLimits& limits,
                                 Clock& clock)
    : link_(std::move(name), map, endpoint, options, clock),
      limits_(limits),
      heartbeat_(&link_.writable("heartbeat")),
      watchdog_timeout_(&link_.writable("watchdog_timeout")),
      system_status_(&map.at("system_status")) {
  const auto names = turntable_axes();
  for (std::size_t i = 0; i < axis_count; ++i) {
    const std::string p = std::string(names[i]) + ".";
    auto ro = [&](const char* n) { return &map.at(p + n); };
    auto rw = [&](const char* n) { return &link_.writable(p + n); };
    axes_[i] = AxisRegs{rw("controlword"),      rw("mode"),
                        rw("target_position"),  rw("target_velocity"),
                        rw("profile_velocity"), rw("profile_acceleration"),
                        rw("position_window"),  rw("position_window_time"),
                        ro("statusword"),       ro("mode_display"),
                        ro("actual_position"),  ro("actual_velocity"),
                        ro("error_code"),       ro("min_position"),
                        ro("max_position"),     ro("max_velocity"),
                        ro("max_acceleration"), ro("axis_flags")};
    const AxisRegs& a = axes_[i];
    status_regs_.insert(status_regs_.end(), {a.statusword, a.mode_display, a.actual_position,
                                             a.actual_velocity, a.error_code});
  }
  status_regs_.push_back(system_status_);
}

ModbusTurntable::~ModbusTurntable() {
  if (link_.lifecycle() == Lifecycle::active) safe_stop();
}

std::int64_t ModbusTurntable::controlword(std::initializer_list<const char*> extra_bits) const {
  const Register& cw = *axes_[0].controlword;
  std::int64_t word = 0;
  for (const char* b : {"switch_on", "enable_voltage", "quick_stop", "enable_operation"}) {
    word |= std::int64_t{1} << *cw.bit(b);
  }
  for (const char* b : extra_bits)
    word |= std::int64_t{1} << *cw.bit(b);
  return word;
}

void ModbusTurntable::connect() {
  link_.require({Lifecycle::disconnected, Lifecycle::fault, Lifecycle::connected}, "connect");
  if (link_.lifecycle() == Lifecycle::connected) return;
  link_.guarded(
      [&] {
        link_.open();
        std::vector<const Register*> setup;
        for (const AxisRegs& a : axes_) {
          setup.insert(setup.end(), {a.min_position, a.max_position, a.max_velocity,
                                     a.max_acceleration, a.axis_flags});
        }
        const Snapshot s = link_.registers().read(setup);
        for (std::size_t i = 0; i < axis_count; ++i) {
          const AxisRegs& a = axes_[i];
          AxisLimits& l = controller_.axes[i];
          l.continuous = s.bit(*a.axis_flags, "continuous");
          l.min_rad = s.value(*a.min_position);
          l.max_rad = s.value(*a.max_position);
          l.max_rate = s.value(*a.max_velocity);
          l.max_accel = s.value(*a.max_acceleration);
        }
      },
      [] {});
  link_.set_lifecycle(Lifecycle::connected);
}

void ModbusTurntable::check_controller_limits() const {
  const auto names = turntable_axes();
  for (std::size_t i = 0; i < axis_count; ++i) {
    const std::string why = limit_mismatch(names[i], limits_.axes[i], controller_.axes[i]);
    if (!why.empty()) throw LimitError(link_.name() + ": " + why);
  }
}

void ModbusTurntable::activate() {
  link_.require({Lifecycle::connected}, "activate");
  check_controller_limits();
  link_.guarded(
      [&] {
        const TurntableState state = read_state();
        if (!state.interlock_closed) {
          throw DeviceError(make_error_code(StatusErrc::device_fault), link_.name(),
                            link_.name() + ": cannot activate with the interlock open");
        }
        RegisterClient& regs = link_.registers();
        regs.write_value(*watchdog_timeout_,
                         std::chrono::duration<double>(limits_.watchdog).count());
        ++heartbeat_value_;
        regs.write_raw(*heartbeat_, heartbeat_value_);
        last_heartbeat_ = link_.clock().now();
        for (std::size_t i = 0; i < axis_count; ++i) {
          const AxisRegs& a = axes_[i];
          const AxisLimits& l = limits_.axes[i];
          targets_[i] = state.axes[i].angle_rad;
          // Hold where it stands; the window time is 0: the driver times the settling itself.
          const std::int64_t reset = std::int64_t{1} << *a.controlword->bit("fault_reset");
          const std::array<std::pair<const Register*, double>, 8> block{
              std::pair{a.controlword, si(*a.controlword, reset)},
              {a.mode, si(*a.mode, *a.mode->value_of("position"))},
              {a.target_position, targets_[i]},
              {a.target_velocity, 0.0},
              {a.profile_velocity, l.max_rate},
              {a.profile_acceleration, l.max_accel},
              {a.position_window, l.in_position_tolerance_rad},
              {a.position_window_time, 0.0}};
          regs.write(block);
          regs.write_raw(*a.controlword, controlword({}));
        }
      },
      [this] { safe_stop(); });
  link_.set_lifecycle(Lifecycle::active);
  Status enabled(link_.clock(), link_.options().poll_interval,
                 [this]() -> std::optional<std::error_code> {
                   const TurntableState s = read();
                   for (const AxisState& a : s.axes) {
                     if (a.fault) return make_error_code(StatusErrc::device_fault);
                     if (!a.enabled) return std::nullopt;
                   }
                   return std::error_code{};
                 });
  if (const std::error_code ec = enabled.wait(std::chrono::seconds(2))) {
    link_.set_lifecycle(Lifecycle::fault);
    safe_stop();
    throw DeviceError(ec, link_.name(), link_.name() + ": the axes did not enable");
  }
}

void ModbusTurntable::deactivate() {
  link_.require({Lifecycle::active}, "deactivate");
  safe_stop();
  link_.guarded(
      [&] {
        for (const AxisRegs& a : axes_)
          link_.registers().write_raw(*a.controlword, 0);
        link_.registers().write_value(*watchdog_timeout_, 0.0);
      },
      [] {});
  link_.set_lifecycle(Lifecycle::connected);
}

void ModbusTurntable::disconnect() {
  if (link_.lifecycle() == Lifecycle::active) {
    try {
      deactivate();
    } catch (const DeviceError&) {
      // Disconnecting anyway: the link is what failed.
    }
  }
  link_.close();
  link_.set_lifecycle(Lifecycle::disconnected);
}

void ModbusTurntable::write_heartbeat_if_due() {
  if (link_.lifecycle() != Lifecycle::active) return;
  const Clock::time_point now = link_.clock().now();
  if (now - last_heartbeat_ < limits_.watchdog / 4) return;
  ++heartbeat_value_;
  link_.registers().write_raw(*heartbeat_, heartbeat_value_);
  last_heartbeat_ = now;
}

TurntableState ModbusTurntable::read_state() {
  write_heartbeat_if_due();
  const Snapshot s = link_.registers().read(status_regs_);
  TurntableState state;
  state.time = link_.clock().now();
  state.interlock_closed = s.bit(*system_status_, "interlock_closed");
  state.watchdog_expired = s.bit(*system_status_, "watchdog_expired");
  for (std::size_t i = 0; i < axis_count; ++i) {
    const AxisRegs& r = axes_[i];
    AxisState& a = state.axes[i];
    a.angle_rad = s.value(*r.actual_position);
    if (limits_.axes[i].continuous) a.angle_rad = wrap_two_pi(a.angle_rad);
    a.rate = s.value(*r.actual_velocity);
    a.mode = mode_of(r.mode_display->symbol_of(s.raw(*r.mode_display)));
    a.enabled = s.bit(*r.statusword, "operation_enabled");
    a.moving = s.bit(*r.statusword, "moving");
    a.in_position = s.bit(*r.statusword, "target_reached");
    a.fault = s.bit(*r.statusword, "fault");
    a.limit = s.bit(*r.statusword, "internal_limit");
    a.interlock_open = s.bit(*r.statusword, "interlock_open");
    a.error_code = static_cast<std::uint16_t>(s.raw(*r.error_code));
  }
  return state;
}

TurntableState ModbusTurntable::read() {
  link_.require({Lifecycle::connected, Lifecycle::active, Lifecycle::fault}, "read");
  const TurntableState state = link_.guarded([&] { return read_state(); }, [this] { safe_stop(); });
  if (link_.lifecycle() == Lifecycle::active) {
    bool fault = state.watchdog_expired || !state.interlock_closed;
    for (const AxisState& a : state.axes)
      fault = fault || a.fault;
    if (fault) {
      link_.set_lifecycle(Lifecycle::fault);
      safe_stop();
    }
  }
  return state;
}

void ModbusTurntable::command(std::size_t axis, const char* mode, double target, double rate) {
  const AxisRegs& a = axes_[axis];
  const AxisLimits& l = limits_.axes[axis];
  const std::array<std::pair<const Register*, double>, 6> block{
      std::pair{a.controlword, si(*a.controlword, controlword({}))},
      {a.mode, si(*a.mode, *a.mode->value_of(mode))},
      {a.target_position, target},
      {a.target_velocity, rate},
      {a.profile_velocity, l.max_rate},
      {a.profile_acceleration, l.max_accel}};
  link_.registers().write(block);
  if (std::string_view(mode) == "position") {
    // The rising edge of "new set-point" starts the move (CiA 402 profile position mode).
    link_.registers().write_raw(*a.controlword, controlword({"new_set_point"}));
  }
}

Status ModbusTurntable::motion_status(std::vector<std::size_t> axes, double tolerance,
                                      Clock::duration settle, bool check_device_bit) {
  // tolerance < 0: each axis' configured tolerance and settle time.
  std::array<std::optional<Clock::time_point>, axis_count> since{};
  return Status(
      link_.clock(), link_.options().poll_interval,
      [this, axes = std::move(axes), tolerance, settle, check_device_bit,
       since]() mutable -> std::optional<std::error_code> {
        if (link_.lifecycle() != Lifecycle::active) return make_error_code(StatusErrc::not_active);
        TurntableState s;
        if (auto failed = read_for_poll(s)) return failed;
        if (link_.lifecycle() != Lifecycle::active)
          return make_error_code(StatusErrc::device_fault);
        bool all = true;
        for (const std::size_t i : axes) {
          const AxisState& a = s.axes[i];
          if (a.fault || !a.enabled) return make_error_code(StatusErrc::device_fault);
          const double tol =
              tolerance < 0.0 ? limits_.axes[i].in_position_tolerance_rad : tolerance;
          const Clock::duration hold = tolerance < 0.0 ? limits_.axes[i].settle_time : settle;
          double err = a.angle_rad - targets_[i];
          if (limits_.axes[i].continuous) err = wrap_pi(err);
          const bool inside = std::fabs(err) <= tol && (!check_device_bit || a.in_position);
          if (!inside) {
            since[i].reset();
            all = false;
            continue;
          }
          if (!since[i]) since[i] = s.time;
          if (s.time - *since[i] < hold) all = false;
        }
        return all ? std::optional<std::error_code>(std::error_code{}) : std::nullopt;
      });
}

Status ModbusTurntable::move_to(Axis axis, double angle_rad) {
  link_.require({Lifecycle::active}, "move");
  const auto i = static_cast<std::size_t>(axis);
  const double target = check_angle(limits_, axis, angle_rad);  // throws before anything is sent
  link_.guarded([&] { command(i, "position", target, 0.0); }, [this] { safe_stop(); });
  targets_[i] = target;
  return motion_status({i}, -1.0, {}, true);
}

Status ModbusTurntable::move_to(const AxisValues& angles_rad) {
  link_.require({Lifecycle::active}, "move");
  AxisValues targets{};
  for (std::size_t i = 0; i < axis_count; ++i) {
    targets[i] = check_angle(limits_, static_cast<Axis>(i), angles_rad[i]);
  }
  link_.guarded(
      [&] {
        for (std::size_t i = 0; i < axis_count; ++i)
          command(i, "position", targets[i], 0.0);
      },
      [this] { safe_stop(); });
  targets_ = targets;
  return motion_status({0, 1, 2}, -1.0, {}, true);
}

Status ModbusTurntable::run_rate(Axis axis, double rate) {
  link_.require({Lifecycle::active}, "run at a rate");
  const auto i = static_cast<std::size_t>(axis);
  check_rate(limits_, axis, rate);
  link_.guarded([&] { command(i, "rate", targets_[i], rate); }, [this] { safe_stop(); });
  rates_[i] = rate;
  const Clock::duration settle = limits_.axes[i].settle_time;
  std::optional<Clock::time_point> since;
  return Status(link_.clock(), link_.options().poll_interval,
                [this, i, rate, settle, since]() mutable -> std::optional<std::error_code> {
                  TurntableState s;
                  if (auto failed = read_for_poll(s)) return failed;
                  const AxisState& a = s.axes[i];
                  if (link_.lifecycle() != Lifecycle::active || a.fault || !a.enabled) {
                    return make_error_code(StatusErrc::device_fault);
                  }
                  // At rate: within 1 % of the rate plus 1e-4 rad/s (0.006 deg/s), the ripple
                  // a rate table is specified for, for the settle time.
                  if (std::fabs(a.rate - rate) > 0.01 * std::fabs(rate) + 1e-4) {
                    since.reset();
                    return std::nullopt;
                  }
                  if (!since) since = s.time;
                  if (s.time - *since < settle) return std::nullopt;
                  return std::error_code{};
                });
}

std::optional<std::error_code> ModbusTurntable::read_for_poll(TurntableState& s) {
  try {
    s = read();
  } catch (const DeviceError& e) {
    return e.code();
  }
  return std::nullopt;
}

Status ModbusTurntable::stop(Axis axis) {
  link_.require({Lifecycle::active}, "stop");
  const auto i = static_cast<std::size_t>(axis);
  link_.guarded([&] { command(i, "abort", targets_[i], 0.0); }, [this] { safe_stop(); });
  rates_[i] = 0.0;
  return Status(link_.clock(), link_.options().poll_interval,
                [this, i]() -> std::optional<std::error_code> {
                  TurntableState s;
                  if (auto failed = read_for_poll(s)) return failed;
                  const AxisState& a = s.axes[i];
                  if (a.fault) return make_error_code(StatusErrc::device_fault);
                  if (a.moving) return std::nullopt;
                  targets_[i] = a.angle_rad;  // it holds where it stopped
                  return std::error_code{};
                });
}

Status ModbusTurntable::settled(double tolerance_rad, Clock::duration settle_time) {
  link_.require({Lifecycle::active}, "wait for the axes to settle");
  return motion_status({0, 1, 2}, tolerance_rad, settle_time, false);
}

void ModbusTurntable::safe_stop() noexcept {
  if (link_.lifecycle() == Lifecycle::disconnected) return;
  for (const AxisRegs& a : axes_) {
    try {
      const std::array<std::pair<const Register*, double>, 2> block{
          std::pair{a.controlword, si(*a.controlword, controlword({}))},
          {a.mode, si(*a.mode, *a.mode->value_of("abort"))}};
      link_.registers().write(block);
    } catch (const DeviceError& e) {
      if (is_link_error(e.code())) return;  // the link is down: the watchdog stops the table
    } catch (...) {
      return;
    }
  }
}

}  // namespace devices::modbus
