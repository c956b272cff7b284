#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "alignment/status.hpp"

namespace alignment {

/// The linear error model of a sensor triad (accelerometers or gyros), in the body frame:
/// measured = bias + (I + k) truth. Units are the triad's own ([m/s^2] or [rad/s]).
struct SensorModel {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  ///< output at zero input
  /// Scale-factor errors on the diagonal; k(i, j), i != j, is axis i's sensitivity to the
  /// input along j (misalignment and non-orthogonality) [dimensionless].
  Eigen::Matrix3d k = Eigen::Matrix3d::Zero();
};

/// The truth a measurement of `model` estimates: (I + k)^-1 (measured - bias), solved once.
Eigen::Vector3d correct(const SensorModel& model, const Eigen::Vector3d& measured);

/// A model's inverse, computed once, for correcting every sample of a record.
class SensorCorrection {
 public:
  /// Inverts I + k; a singular one (never a sensor's) leaves valid() false and NaN outputs.
  explicit SensorCorrection(const SensorModel& model);

  /// The corrected sample: (I + k)^-1 (measured - bias).
  Eigen::Vector3d operator()(const Eigen::Vector3d& measured) const {
    return inverse_ * (measured - bias_);
  }
  /// Whether I + k could be inverted.
  bool valid() const noexcept { return valid_; }

 private:
  Eigen::Vector3d bias_;
  Eigen::Matrix3d inverse_;
  bool valid_ = false;
};

/// One position (or one rate run) of a calibration: the mean true input and the mean output.
struct SensorObservation {
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();     ///< what the triad must sense
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();  ///< what it gave, averaged
  double sigma = 0.0;  ///< 1-sigma of each component of `measured` (noise over the averaging)
};

/// Result of a least-squares fit of the linear model to calibration observations.
struct SensorFit {
  Status status = Status::ok;
  SensorModel model;
  Eigen::Vector3d bias_sigma = Eigen::Vector3d::Zero();  ///< 1-sigma, from the a-priori sigmas
  Eigen::Matrix3d k_sigma = Eigen::Matrix3d::Zero();     ///< 1-sigma of each element of k
  /// Per observation: measured less the fitted model's prediction.
  std::vector<Eigen::Vector3d> residuals;
  Eigen::Vector3d rms_residual = Eigen::Vector3d::Zero();  ///< per axis
  Eigen::Vector3d max_residual = Eigen::Vector3d::Zero();  ///< per axis, absolute
  /// Sum over axes of the squared weighted residuals over the degrees of freedom, 3 (n - 4):
  /// about 1 when the sigmas are honest; NaN with no degrees of freedom (n = 4).
  double chi2_per_dof = std::numeric_limits<double>::quiet_NaN();
  double condition = 0.0;  ///< 2-norm condition number of the column-scaled weighted design
  std::size_t observations = 0;
};

/// Weighted least squares of the model, per output axis i: measured_i - truth_i =
/// bias_i + k(i, :) truth, four unknowns on the design [1, truth^T] shared by the three axes.
/// Refuses fewer than 4 observations (too_few_distinct), a NaN or infinity (non_finite), a
/// sigma that is not positive (invalid_config), and truths that do not span three dimensions
/// with an offset, or a scaled design condition above max_fit_condition (ill_conditioned).
SensorFit fit_sensor_model(std::span<const SensorObservation> observations);

}  // namespace alignment
