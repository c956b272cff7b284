#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "alignment/status.hpp"

namespace alignment {

/// A cubic y = k0 + k1 x + k2 x^2 + k3 x^3 fitted over [x_min, x_max]: the form of the paper's
/// eq. 15 (x = sensor temperature) and eq. 16 (x = the warm-up left, alignment/warmup.hpp).
struct Cubic {
  std::array<double, 4> k{};  ///< coefficients in x's and y's own units
  double x_min = 0.0;         ///< fitted range; outside it the end values hold
  double x_max = 0.0;
  double rms_residual = 0.0;  ///< of the fit, in y's unit
  double max_residual = 0.0;
  std::size_t points = 0;

  /// y at x, with x held inside the fitted range: a cubic is not extrapolated.
  double operator()(double x) const;
};

/// Result of a least-squares cubic fit.
struct CubicFit {
  Status status = Status::ok;
  Cubic cubic;
  double condition = 0.0;  ///< 2-norm condition number of the scaled design matrix
};

/// Largest condition number of the scaled design matrix a fit accepts: the relative error of
/// the coefficients is at most about condition x 1e-16, so 1e7 keeps nine good digits.
inline constexpr double max_fit_condition = 1e7;

/// Least-squares cubic through (x, y), solved on x scaled to [-1, 1]. Refuses fewer than four
/// distinct x (too_few_distinct), NaN or infinite data (non_finite), unequal lengths
/// (empty_input) and a design matrix above max_fit_condition (ill_conditioned).
CubicFit fit_cubic(std::span<const double> x, std::span<const double> y);

}  // namespace alignment
