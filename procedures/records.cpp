#include "procedures/records.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "devices/text.hpp"

// step_kind_names names each alternative of Step, in order.
static_assert(std::variant_size_v<procedures::Step> == procedures::step_kind_names.size());

namespace procedures {
namespace {

// A value as a message shows it.
std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

// Refuses a set that is not of `kind` or not whole (check_coefficients()).
void check_kind(const CoefficientSet& set, CoefficientKind kind) {
  if (set.kind != kind) {
    throw std::invalid_argument(std::string(to_string(set.kind)) + " coefficients of IMU '" +
                                set.imu_serial + "' given as " + to_string(kind) + " coefficients");
  }
  check_coefficients(set);
}

// The cubics of a set placed by their `axis` index (check_coefficients() has refused a
// missing or repeated axis, which would silently leave one accelerometer uncompensated).
std::array<alignment::Cubic, 3> cubics_by_axis(const CoefficientSet& set, CoefficientKind kind) {
  check_kind(set, kind);
  std::array<alignment::Cubic, 3> cubics;
  for (const AxisCoefficients& axis : set.axes)
    cubics[axis.axis] = axis.cubic;
  return cubics;
}

}  // namespace

const char* step_kind(const Step& step) noexcept {
  return step_kind_names[step.index()];
}

const std::string& step_name(const Step& step) noexcept {
  return std::visit([](const auto& s) -> const std::string& { return s.name; }, step);
}

void check_coefficients(const CoefficientSet& set) {
  const std::string what = std::string(to_string(set.kind)) + " coefficients of IMU '" +
                           devices::printable(set.imu_serial) + "'";
  if (const auto fault = devices::serial_fault(set.imu_serial)) {
    throw std::invalid_argument(what + ": the serial " + *fault);
  }
  if (!std::isnan(set.air_min_c) || !std::isnan(set.air_max_c)) {
    if (!(set.air_min_c <= set.air_max_c)) {
      throw std::invalid_argument(what + ": air domain " + number(set.air_min_c) + ".." +
                                  number(set.air_max_c) + " deg C is not a range");
    }
  }
  if (has_warmup_argument(set)) {
    for (const double tau : {set.thermal.on_tau_s, set.thermal.off_tau_s}) {
      if (!(tau > 0.0 && std::isfinite(tau))) {
        throw std::invalid_argument(what + ": thermal time constant " + number(tau) +
                                    " s is not a positive number");
      }
    }
    if (!std::isfinite(set.ambient_ref_c) || !(set.ambient_min_c <= set.ambient_max_c) ||
        !std::isfinite(set.ambient_min_c) || !std::isfinite(set.ambient_max_c)) {
      throw std::invalid_argument(what + ": ambient " + number(set.ambient_min_c) + ".." +
                                  number(set.ambient_max_c) + " deg C about " +
                                  number(set.ambient_ref_c) + " is not a range");
    }
  }
  std::array<bool, 3> seen{};
  for (const AxisCoefficients& axis : set.axes) {
    if (axis.axis >= seen.size() || seen[axis.axis]) {
      throw std::invalid_argument(what + ": axis " + std::to_string(axis.axis) +
                                  " is out of range 0..2 or repeated");
    }
    seen[axis.axis] = true;
    const std::string at = what + ": axis " + axis_names[axis.axis] + ": ";
    const alignment::Cubic& c = axis.cubic;
    const TriadRow& t = axis.triad;
    const bool triad = is_triad(set.kind);
    const std::vector<double> values =
        triad ? std::vector<double>{t.bias,         t.k[0],        t.k[1],       t.k[2],
                                    t.bias_sigma,   t.k_sigma[0],  t.k_sigma[1], t.k_sigma[2],
                                    t.rms_residual, t.max_residual}
              : std::vector<double>{c.k[0],
                                    c.k[1],
                                    c.k[2],
                                    c.k[3],
                                    c.x_min,
                                    c.x_max,
                                    c.rms_residual,
                                    c.max_residual,
                                    axis.ambient_k[0],
                                    axis.ambient_k[1],
                                    axis.ambient_k[2]};
    for (const double value : values) {
      if (!std::isfinite(value)) throw std::invalid_argument(at + "a value is not finite");
    }
    // What a fit gives: a sigma or a residual is a magnitude.
    const auto magnitude = [&](const char* key, double value) {
      if (value < 0.0) throw std::invalid_argument(at + key + " " + number(value) + " is negative");
    };
    if (triad) {
      magnitude("bias_sigma", t.bias_sigma);
      for (const double sigma : t.k_sigma)
        magnitude("k_sigma", sigma);
      magnitude("rms_residual", t.rms_residual);
      magnitude("max_residual", t.max_residual);
      for (const double k : t.k) {
        if (!(std::fabs(k) <= max_triad_k)) {
          throw std::invalid_argument(at + "k " + number(k) + " is outside +-" +
                                      number(max_triad_k) +
                                      " (no triad's; I + k could be singular)");
        }
      }
      continue;
    }
    if (!(c.x_min < c.x_max)) {
      throw std::invalid_argument(at + "range " + number(c.x_min) + ".." + number(c.x_max) +
                                  " is empty or reversed");
    }
    magnitude("rms_residual", c.rms_residual);
    magnitude("max_residual", c.max_residual);
    if (c.points < 4) {
      throw std::invalid_argument(at + std::to_string(c.points) +
                                  " points; a cubic fit takes at least four");
    }
  }
  if (set.axes.size() != seen.size()) {
    throw std::invalid_argument(what + ": " + std::to_string(set.axes.size()) +
                                " axes instead of three");
  }
}

bool has_warmup_argument(const CoefficientSet& set) noexcept {
  return set.kind == CoefficientKind::slope && !std::isnan(set.thermal.on_tau_s);
}

alignment::WarmupCompensation warmup_compensation(const CoefficientSet& set) {
  check_kind(set, CoefficientKind::slope);
  if (!has_warmup_argument(set)) {
    throw std::invalid_argument("slope coefficients of IMU '" + devices::printable(set.imu_serial) +
                                "' (" + set.source +
                                ") are fitted against the rise above the chamber air, which this "
                                "build does not apply: run calibrate-slope again");
  }
  alignment::WarmupCompensation w;
  w.thermal = set.thermal;
  w.ambient_ref_c = set.ambient_ref_c;
  w.ambient_min_c = set.ambient_min_c;
  w.ambient_max_c = set.ambient_max_c;
  for (const AxisCoefficients& axis : set.axes) {
    w.axes[axis.axis] = axis.cubic;
    for (std::size_t j = 0; j < 3; ++j)
      w.ambient_k[axis.axis][j] = axis.ambient_k[j];
  }
  return w;
}

CoefficientSet slope_coefficient_set(const alignment::WarmupCompensation& w,
                                     const std::string& imu_serial, const std::string& source) {
  CoefficientSet set;
  set.imu_serial = imu_serial;
  set.kind = CoefficientKind::slope;
  set.source = source;
  set.thermal = w.thermal;
  set.ambient_ref_c = w.ambient_ref_c;
  set.ambient_min_c = w.ambient_min_c;
  set.ambient_max_c = w.ambient_max_c;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    AxisCoefficients a;
    a.axis = axis;
    a.cubic = w.axes[axis];
    for (std::size_t j = 0; j < 3; ++j)
      a.ambient_k[j] = w.ambient_k[axis][j];
    set.axes.push_back(a);
  }
  return set;
}

bool accel_triad_applies(const std::optional<CoefficientSet>& temperature,
                         const CoefficientSet& accel_triad) noexcept {
  return !temperature || accel_triad.id < temperature->id;
}

alignment::SensorModel sensor_model(const CoefficientSet& set, CoefficientKind kind) {
  check_kind(set, kind);
  alignment::SensorModel model;
  for (const AxisCoefficients& axis : set.axes) {
    const auto i = static_cast<Eigen::Index>(axis.axis);
    model.bias(i) = axis.triad.bias;
    for (Eigen::Index j = 0; j < 3; ++j)
      model.k(i, j) = axis.triad.k[j];
  }
  return model;
}

alignment::ImuCompensation to_compensation(const std::optional<CoefficientSet>& temperature,
                                           const std::optional<CoefficientSet>& slope,
                                           const std::optional<CoefficientSet>& accel_triad,
                                           const std::optional<CoefficientSet>& gyro_triad) {
  alignment::ImuCompensation compensation;
  if (accel_triad && accel_triad_applies(temperature, *accel_triad)) {
    compensation.accel_triad = sensor_model(*accel_triad, CoefficientKind::accelerometer_triad);
  }
  if (gyro_triad) compensation.gyro_triad = sensor_model(*gyro_triad, CoefficientKind::gyro_triad);
  if (temperature) {
    compensation.temperature = cubics_by_axis(*temperature, CoefficientKind::temperature);
  }
  // A slope set of the former argument (the rise above the chamber air) is not applied: the
  // alignments that asked for it say that it is missing.
  if (slope && has_warmup_argument(*slope)) compensation.slope = warmup_compensation(*slope);
  return compensation;
}

}  // namespace procedures
