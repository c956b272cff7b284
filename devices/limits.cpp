#include "devices/limits.hpp"

#include <cmath>
#include <cstdio>

#include "alignment/units.hpp"

namespace devices {
namespace {

std::string fmt(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

std::string key(Axis axis) {
  return std::string("limits.turntable.") + to_string(axis);
}

}  // namespace

const char* to_string(Axis axis) noexcept {
  switch (axis) {
    case Axis::outer:
      return "outer";
    case Axis::middle:
      return "middle";
    case Axis::inner:
      return "inner";
  }
  return "?";
}

double check_angle(const TurntableLimits& limits, Axis axis, double angle_rad) {
  const AxisLimits& l = limits.axes[static_cast<std::size_t>(axis)];
  if (!std::isfinite(angle_rad)) {
    throw LimitError(std::string("turntable: ") + to_string(axis) + " angle is not a number");
  }
  if (l.continuous) {
    const double turn = alignment::two_pi;
    const double wrapped = std::fmod(std::fmod(angle_rad, turn) + turn, turn);
    return wrapped >= turn ? 0.0 : wrapped;
  }
  if (angle_rad < l.min_rad || angle_rad > l.max_rad) {
    throw LimitError(std::string("turntable: ") + to_string(axis) + " angle " +
                     fmt(alignment::degrees(angle_rad)) + " deg is outside [" +
                     fmt(alignment::degrees(l.min_rad)) + ", " +
                     fmt(alignment::degrees(l.max_rad)) + "] deg (" + key(axis) + ")");
  }
  return angle_rad;
}

void check_rate(const TurntableLimits& limits, Axis axis, double rate) {
  const AxisLimits& l = limits.axes[static_cast<std::size_t>(axis)];
  if (!std::isfinite(rate)) {
    throw LimitError(std::string("turntable: ") + to_string(axis) + " rate is not a number");
  }
  if (!l.continuous && rate != 0.0) {
    throw LimitError(std::string("turntable: ") + to_string(axis) +
                     " axis is not continuous: rate mode would run it to its end of travel (" +
                     key(axis) + ".continuous)");
  }
  if (std::fabs(rate) > l.max_rate) {
    throw LimitError(std::string("turntable: ") + to_string(axis) + " rate " +
                     fmt(alignment::degrees(rate)) + " deg/s is beyond the limit " +
                     fmt(alignment::degrees(l.max_rate)) + " deg/s (" + key(axis) +
                     ".max_rate_dps)");
  }
}

void check_set_point(const ChamberLimits& limits, double temp_c) {
  if (!std::isfinite(temp_c) || temp_c < limits.min_set_point_c ||
      temp_c > limits.max_set_point_c) {
    throw LimitError("chamber: set point " + fmt(temp_c) + " deg C is outside [" +
                     fmt(limits.min_set_point_c) + ", " + fmt(limits.max_set_point_c) +
                     "] deg C (limits.chamber.min_set_point_c, max_set_point_c)");
  }
}

void check_ramp(const ChamberLimits& limits, double ramp_c_per_min) {
  if (!(ramp_c_per_min > 0.0)) {
    throw LimitError(
        "chamber: the controller's ramp to set point is off, so a set point would "
        "change the air as fast as the chamber can (limits.chamber.max_ramp_c_per_min " +
        fmt(limits.max_ramp_c_per_min) + " deg C/min)");
  }
  if (ramp_c_per_min > limits.max_ramp_c_per_min) {
    throw LimitError("chamber: the controller ramps at " + fmt(ramp_c_per_min) +
                     " deg C/min, faster than limits.chamber.max_ramp_c_per_min " +
                     fmt(limits.max_ramp_c_per_min) + " deg C/min");
  }
}

}  // namespace devices
