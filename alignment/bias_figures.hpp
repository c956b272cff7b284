#pragma once

#include <cstddef>
#include <limits>
#include <span>

#include <Eigen/Core>

#include "alignment/status.hpp"

namespace alignment {

/// The p-quantile of the chi-square distribution with `dof` degrees of freedom: the x with
/// P(dof / 2, x / 2) = p, P the regularized lower incomplete gamma function. NaN for p outside
/// (0, 1) or dof not positive.
double chi_square_quantile(double p, double dof);

/// Turn-on-to-turn-on bias repeatability (IEEE Std 952 / 1293): the spread of the biases of
/// separate power-ons, per axis, with the confidence interval of that standard deviation.
struct Repeatability {
  Status status = Status::ok;
  std::size_t n = 0;                                     ///< power-ons
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();        ///< mean bias, in the biases' unit
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();       ///< sample standard deviation (n - 1)
  Eigen::Vector3d sigma_low = Eigen::Vector3d::Zero();   ///< lower end of the interval
  Eigen::Vector3d sigma_high = Eigen::Vector3d::Zero();  ///< upper end of the interval
};

/// The repeatability of `biases` (one per power-on) with a two-sided `confidence` interval
/// from the chi-square distribution of n - 1 degrees of freedom:
/// sigma sqrt((n - 1) / chi2((1 +- confidence) / 2, n - 1)). Refuses fewer than 2 biases
/// (too_few_distinct), a NaN or infinity (non_finite) and a confidence outside (0, 1)
/// (invalid_config).
Repeatability turn_on_repeatability(std::span<const Eigen::Vector3d> biases,
                                    double confidence = 0.95);

/// How long after power-on the bias settles (IEEE Std 952 warm-up time).
struct WarmupTime {
  Status status = Status::ok;
  /// False when the bias last left the band within the final window of the end: the record
  /// is too short to say it settled, and time_s is then only a lower bound.
  bool settled = false;
  /// The first time from which every later point of every axis stays within the band of the
  /// final level [s since power-on]; the first point's time when none ever leaves it.
  double time_s = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d final_level = Eigen::Vector3d::Zero();  ///< mean over the final window
};

/// Warm-up time of a bias record: `bias` are moving means (the caller averages, e.g. 10 s
/// means) at `t_s` since power-on (best the centre of each mean's window), in increasing time;
/// `band` the half-width allowed around the final level (the bias's unit); `final_window_s` the
/// span at the end whose mean is the final level. Refuses empty or unequal inputs (empty_input), a
/// NaN or infinity (non_finite), times that do not increase (irregular_interval) and a band or
/// window not positive (invalid_config). The final level is the record's own: a bias still
/// drifting by less than the band over the final window reads as settled, so the window should
/// be long against the warm-up's time constant.
WarmupTime warmup_time(std::span<const double> t_s, std::span<const Eigen::Vector3d> bias,
                       double band, double final_window_s);

}  // namespace alignment
