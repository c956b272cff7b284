#include "procedures/records.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <variant>

namespace procedures {
namespace {

// One overload per step type, so adding a step kind without naming it fails to compile.
struct StepKindName {
  const char* operator()(const SoakStep&) const noexcept { return "soak"; }
  const char* operator()(const AlignStep&) const noexcept { return "align"; }
  const char* operator()(const SeriesStep&) const noexcept { return "series"; }
  const char* operator()(const TemperatureCalibrationStep&) const noexcept {
    return "calibrate-temperature";
  }
  const char* operator()(const SlopeCalibrationStep&) const noexcept { return "calibrate-slope"; }
};

// The cubics of a set placed by their `axis` index. A missing or repeated axis would silently
// leave one accelerometer uncompensated, so it is refused.
std::array<alignment::Cubic, 3> cubics_by_axis(const CoefficientSet& set, CoefficientKind kind) {
  const std::string what =
      std::string(to_string(set.kind)) + " coefficients of IMU '" + set.imu_serial + "'";
  if (set.kind != kind) {
    throw std::invalid_argument(what + " given as " + to_string(kind) + " coefficients");
  }
  std::array<alignment::Cubic, 3> cubics;
  std::array<bool, 3> seen{};
  for (const AxisCoefficients& axis : set.axes) {
    if (axis.axis >= cubics.size() || seen[axis.axis]) {
      throw std::invalid_argument(what + ": axis " + std::to_string(axis.axis) +
                                  " is out of range 0..2 or repeated");
    }
    seen[axis.axis] = true;
    cubics[axis.axis] = axis.cubic;
  }
  if (set.axes.size() != cubics.size()) {
    throw std::invalid_argument(what + ": " + std::to_string(set.axes.size()) +
                                " axes instead of three");
  }
  return cubics;
}

}  // namespace

const char* to_string(Start start) noexcept {
  switch (start) {
    case Start::cold:
      return "cold";
    case Start::warm:
      return "warm";
    case Start::restart:
      return "restart";
  }
  return "?";
}

const char* to_string(CompensationSet set) noexcept {
  switch (set) {
    case CompensationSet::none:
      return "none";
    case CompensationSet::temperature:
      return "temperature";
    case CompensationSet::temperature_slope:
      return "temperature+slope";
  }
  return "?";
}

const char* to_string(CoefficientKind kind) noexcept {
  switch (kind) {
    case CoefficientKind::temperature:
      return "temperature";
    case CoefficientKind::slope:
      return "slope";
  }
  return "?";
}

const char* step_kind(const Step& step) noexcept {
  return std::visit(StepKindName{}, step);
}

const std::string& step_name(const Step& step) noexcept {
  return std::visit([](const auto& s) -> const std::string& { return s.name; }, step);
}

const char* to_string(Outcome outcome) noexcept {
  switch (outcome) {
    case Outcome::pass:
      return "PASS";
    case Outcome::fail:
      return "FAIL";
    case Outcome::error:
      return "ERROR";
    case Outcome::aborted:
      return "ABORTED";
  }
  return "?";
}

std::optional<Outcome> outcome_from_string(const std::string& text) noexcept {
  for (const Outcome outcome : {Outcome::pass, Outcome::fail, Outcome::error, Outcome::aborted}) {
    if (text == to_string(outcome)) return outcome;
  }
  return std::nullopt;
}

alignment::AccelCompensation to_compensation(const std::optional<CoefficientSet>& temperature,
                                             const std::optional<CoefficientSet>& slope) {
  alignment::AccelCompensation compensation;
  if (temperature) {
    compensation.temperature = cubics_by_axis(*temperature, CoefficientKind::temperature);
  }
  if (slope) {
    compensation.slope = cubics_by_axis(*slope, CoefficientKind::slope);
    // A set stored before its domain was recorded holds at any chamber air.
    if (!std::isnan(slope->air_min_c)) compensation.slope_air_min_c = slope->air_min_c;
    if (!std::isnan(slope->air_max_c)) compensation.slope_air_max_c = slope->air_max_c;
  }
  return compensation;
}

}  // namespace procedures
