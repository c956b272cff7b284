#pragma once

#include <cstddef>
#include <limits>
#include <string>

#include "alignment/units.hpp"

/// Numbers and names that more than one part of the report shares (the model's cross-validation,
/// report.md, report.json).
namespace reports {

/// A value a row does not have (no alignment with its set): an empty cell, null in JSON.
inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// Bias [m/s^2 per deg C^i] in micro-g per deg C^i, the unit of accelerometer specifications.
inline double to_ug(double bias_mps2) {
  return bias_mps2 / (1e-6 * alignment::g0);
}

/// "x", "y" or "z" for a body axis index.
std::string axis_name(std::size_t axis);

}  // namespace reports
