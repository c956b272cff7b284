#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alignment/status.hpp"

namespace alignment {

/// Fewest independent clusters (K = N / m) an Allan point rests on: its relative error
/// 1 / sqrt(2 (K - 1)) is then at most 25 %.
inline constexpr std::size_t min_allan_clusters = 9;

/// The cumulative sums of a record's increments, for an Allan deviation (IEEE Std 952 / 1293).
/// Increments are angle [rad] or velocity [m/s] increments, one per sample. Memory is bounded:
/// when the stored sums reach the cap, every other one is dropped (pairs of increments merged),
/// which halves the resolution and doubles the base interval, so a record of any length at any
/// rate fits.
class AllanAccumulator {
 public:
  /// `interval_s`: the sample interval [s]; `cap`: the most increments kept (at least 16,
  /// rounded up to an even number; 24 bytes each, so the default's 4 Mi take 100 MB, an
  /// unmerged 5.8 h at 200 Hz).
  explicit AllanAccumulator(double interval_s, std::size_t cap = std::size_t{1} << 22);

  /// Adds one sample's increment. A NaN or infinity is refused (Status::non_finite) and counted
  /// in rejected(): it would poison every later sum. The record then has a hole that the sums
  /// close up, so a caller should treat rejected() > 0 as lost samples.
  Status add(const Eigen::Vector3d& increment);

  /// The sample interval the accumulator was made with [s].
  double sample_interval_s() const noexcept { return interval_s_; }
  /// The interval of one stored increment: the sample interval times merged() [s].
  double base_interval_s() const noexcept { return interval_s_ * static_cast<double>(factor_); }
  /// Samples per stored increment (a power of 2).
  std::size_t merged() const noexcept { return factor_; }
  /// Stored increments N at the base interval (samples still pending a merge are left out).
  std::size_t size() const noexcept { return sums_.size() - 1; }
  /// Samples accepted.
  std::size_t samples() const noexcept { return samples_; }
  /// Samples refused as non-finite.
  std::size_t rejected() const noexcept { return rejected_; }
  /// Whether the sample interval is usable (finite and positive).
  bool valid() const noexcept { return interval_s_ > 0.0; }
  /// The cumulative sums theta_0 = 0, theta_1, ... at the base interval, less a linear trend
  /// (the Allan variance does not see one, and it keeps the sums small).
  const std::vector<Eigen::Vector3d>& sums() const noexcept { return sums_; }

 private:
  double interval_s_;
  std::size_t cap_;
  std::size_t factor_ = 1;
  std::vector<Eigen::Vector3d> sums_{Eigen::Vector3d::Zero()};
  Eigen::Vector3d trend_ = Eigen::Vector3d::Zero();  // the first increment, taken off each
  Eigen::Vector3d pending_ = Eigen::Vector3d::Zero();
  std::size_t pending_count_ = 0;
  std::size_t samples_ = 0;
  std::size_t rejected_ = 0;
};

/// One point of an Allan deviation curve.
struct AllanPoint {
  double tau_s = 0.0;  ///< cluster time m tau0 [s]
  std::size_t m = 0;   ///< cluster size in samples of the record
  /// Allan deviation per axis, in rate units ([rad/s] or [m/s^2]).
  Eigen::Vector3d adev = Eigen::Vector3d::Zero();
  double clusters = 0.0;        ///< independent clusters K = floor(N / m)
  double relative_error = 0.0;  ///< 1-sigma relative error of adev, 1 / sqrt(2 (K - 1))
};

/// Overlapping Allan deviation at octave-spaced cluster sizes m = 1, 2, 4, ... stored
/// increments (merged() samples each) while K = N / m >= min_allan_clusters. Empty when the record
/// holds fewer than min_allan_clusters increments or the accumulator is not valid().
std::vector<AllanPoint> allan_deviation(const AllanAccumulator& accumulator);

/// Whether the record can give an Allan point at cluster time `tau_s`: too_short when it holds
/// fewer than min_allan_clusters clusters of it, invalid_config for tau_s not positive or below
/// the accumulator's base interval (its resolution after merging).
Status check_cluster_time(const AllanAccumulator& accumulator, double tau_s);

/// IEEE Std 952's factor between the bias instability B and the flat floor of the Allan
/// deviation it makes: floor = B sqrt(2 ln 2 / pi) = 0.664 B.
inline const double bias_instability_factor = std::sqrt(2.0 * std::log(2.0) / std::numbers::pi);

/// A noise coefficient read off an Allan deviation curve.
struct NoiseTerm {
  bool found = false;
  double value = 0.0;           ///< the coefficient, in the units its term states
  double tau_s = 0.0;           ///< the cluster time it was read at [s]
  double relative_error = 0.0;  ///< 1-sigma, of the best point used
  std::string note;             ///< empty when found, else why not
};

/// The noise terms of one axis (IEEE Std 952 annex C).
struct NoiseTerms {
  /// Angle random walk [rad/sqrt(s)] or velocity random walk [m/s/sqrt(s)]: the -1/2 slope line
  /// through the points from the first while the local slope is -1/2 +- 0.15, read at
  /// tau = 1 s; the points weigh 2 (K - 1), their inverse relative variance.
  NoiseTerm random_walk;
  /// The flat minimum over 0.664 (sqrt(2 ln 2 / pi)) [rad/s] or [m/s^2]; not found when the
  /// minimum is at the longest cluster time (still falling) or at the shortest.
  NoiseTerm bias_instability;
  /// Rate random walk [rad/s/sqrt(s)] or its accelerometer analogue [m/s^2/sqrt(s)]: the +1/2
  /// slope line through the points after the minimum whose local slope is +1/2 +- 0.15, less
  /// the random walk's white part N^2 / tau, read at tau = 3 s.
  NoiseTerm rate_random_walk;
};

/// The noise terms of each axis of an Allan deviation curve (allan_deviation()'s points, in
/// increasing tau). A term that cannot be read is not found and its note says why.
std::array<NoiseTerms, 3> noise_terms(const std::vector<AllanPoint>& points);

/// Allan variance of white rate noise of density `n` (ARW or VRW) at `tau`: n^2 / tau.
double allan_variance_white(double n, double tau);
/// Allan variance of a rate random walk of density `k` at `tau`: k^2 tau / 3.
double allan_variance_rate_random_walk(double k, double tau);
/// Allan variance of a first-order Gauss-Markov rate of stationary 1-sigma `sigma` and
/// correlation time `tc` at `tau`: (sigma tc / tau)^2 (2x - 3 + 4 e^-x - e^-2x), x = tau / tc.
double allan_variance_gauss_markov(double sigma, double tc, double tau);

}  // namespace alignment
