#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alignment/allan.hpp"
#include "alignment/bias_figures.hpp"
#include "alignment/imu_sample.hpp"

/// The figures of an IMU characterisation's records (docs/characterisation.md).
namespace reports {

/// What to compute from a static record, and what the IMU truly sensed during it.
struct StaticRecordOptions {
  /// The means of the in-run bias stability: their 1-sigma spread is the figure [s].
  double averaging_s = 100.0;
  /// Cold records: the accelerometer band of the warm-up time [m/s^2] (10 s means against the
  /// mean of the record's last quarter). No warm-up figure without it.
  std::optional<double> warmup_band_mps2;
  /// Cluster times the record must resolve [s]: a warning for each it cannot
  /// (alignment::check_cluster_time).
  std::vector<double> cluster_times_s;
  /// What the accelerometers sense at rest, body axes [m/s^2]: the bias is the mean output less
  /// this (C_n^b g^n; zero gives the mean output itself).
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();
  /// The Earth rate in body axes [rad/s], taken off the gyros' mean output likewise.
  Eigen::Vector3d rate_b = Eigen::Vector3d::Zero();
};

/// The figures of one static record; every figure that could not be read, or should not be
/// trusted, has its line in `warnings`.
struct StaticRecordFigures {
  std::size_t samples = 0;   ///< samples used (finite ones)
  double hours = 0.0;        ///< their span, samples x interval [h]
  std::size_t rejected = 0;  ///< samples left out for a NaN or an infinity
  /// Overlapping Allan deviations, octave-spaced, [rad/s] and [m/s^2].
  std::vector<alignment::AllanPoint> gyro_adev;
  std::vector<alignment::AllanPoint> accel_adev;
  /// The noise terms per axis read off them (alignment::noise_terms, its units).
  std::array<alignment::NoiseTerms, 3> gyro_terms;
  std::array<alignment::NoiseTerms, 3> accel_terms;
  /// Mean output less rate_b [rad/s] and less specific_force_b [m/s^2].
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
  /// In-run bias stability: the 1-sigma spread (n - 1) of consecutive averaging_s means
  /// [rad/s], [m/s^2]; zero with fewer than two means.
  Eigen::Vector3d gyro_in_run_sigma = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_in_run_sigma = Eigen::Vector3d::Zero();
  std::size_t in_run_means = 0;  ///< the means behind them
  /// The accelerometers' warm-up time from 10 s means, when warmup_band_mps2 was given.
  std::optional<alignment::WarmupTime> warmup;
  /// The requested cluster times the record cannot resolve [s], each also in `warnings`.
  std::vector<double> unresolved_cluster_times_s;
  /// Every flagged figure, in words a technician reads.
  std::vector<std::string> warnings;
};

/// The figures of a static record at `rate_hz`: its Allan deviations and noise terms, biases,
/// in-run stability and (cold) warm-up time. Samples with a NaN or an infinity are left out and
/// counted; steps of t_s that are not 1 / rate_hz (lost or repeated samples) are warned of, and
/// the figures computed as if the samples were contiguous. Never throws for the data: an empty
/// or useless record gives empty curves and warnings. rate_hz must be positive and finite
/// (otherwise a warning and nothing else).
StaticRecordFigures static_record_figures(std::span<const alignment::ImuSample> samples,
                                          double rate_hz, const StaticRecordOptions& options);

}  // namespace reports
