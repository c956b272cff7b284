#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "alignment/imu_sample.hpp"
#include "alignment/sensor_model.hpp"
#include "alignment/status.hpp"

namespace alignment {

/// A cubic y = k0 + k1 x + k2 x^2 + k3 x^3 fitted over [x_min, x_max]: the form of the paper's
/// eq. 15 (x = sensor temperature) and eq. 16 (x = the sensor's rise above the chamber air).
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

/// Compensation of one IMU; every part may be absent. The triads' linear models (a
/// multi-position and a rate calibration, docs/characterisation.md) come first, then eq. 15 and
/// eq. 16 on the corrected accelerometers.
struct ImuCompensation {
  /// Bias, scale factors and misalignments of the accelerometers [m/s^2] and of the gyros
  /// [rad/s]: each sample becomes (I + k)^-1 (output - bias).
  std::optional<SensorModel> accel_triad;
  std::optional<SensorModel> gyro_triad;
  /// Eq. 15: bias against the sensor temperature [m/s^2 vs deg C].
  std::optional<std::array<Cubic, 3>> temperature;
  /// Eq. 16: the warm-up (slope) bias left after eq. 15 against the sensor's rise above the
  /// chamber air, zero at the warm end of the fitted range [m/s^2 vs deg C]. It holds over its
  /// cubics' [x_min, x_max] and over the chamber air it was fitted in.
  std::optional<std::array<Cubic, 3>> slope;
  double slope_air_min_c = -std::numeric_limits<double>::infinity();  ///< [deg C]
  double slope_air_max_c = std::numeric_limits<double>::infinity();
};

/// How far below the fitted range a window's first rise above the air may start and still be
/// corrected by eq. 16 [deg C]: a soaked IMU starts at 0 within the temperature reading's noise
/// (3 mK) and the chamber's regulation, and the lowest fitted bin is at 0 to 0.01 deg C.
inline constexpr double slope_argument_margin_c = 0.05;

/// Whether eq. 16 corrects a window, and why not.
enum class SlopeUse {
  applied,       ///< the window starts inside the set's domain
  no_set,        ///< the compensation has no eq. 16 part
  already_warm,  ///< the IMU starts above the fitted rise: no warm-up left to correct
  below_range,   ///< the IMU starts colder than the air by more than the margin
  air_outside,   ///< the chamber air is outside the air the set was fitted in
};
/// A sentence saying why eq. 16 was not applied; empty for applied and no_set.
const char* describe(SlopeUse use) noexcept;

/// Whether the eq. 16 part of `c` corrects a window whose first sample is `first_temp_c` with the
/// chamber air at `air_c`.
SlopeUse slope_use(const ImuCompensation& c, double first_temp_c, double air_c);

/// An IMU at rest at a known attitude, recorded for a calibration.
struct CalibrationRecord {
  std::span<const ImuSample> samples;
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();  ///< what it must sense, C_n^b g^n
  double air_temp_c = 0.0;  ///< the chamber air during the record [deg C]
};

/// What a calibration fits its cubics against.
enum class CalibrationArgument {
  temperature,     ///< eq. 15: the sensor temperature
  rise_above_air,  ///< eq. 16: the sensor temperature less the chamber air
};

/// Per-axis cubic fits of an accelerometer calibration.
struct AxisFits {
  Status status = Status::ok;  ///< the first axis's failure, if any
  std::array<CubicFit, 3> axes;
};

/// How a calibration bins its data.
struct CalibrationBinning {
  double width_c = 0.01;  ///< bin width of the argument [deg C]
  /// Bins with fewer samples are left out: at the ends of the range the temperature reading's
  /// noise scatters a few samples into bins of their own, whose means are mostly noise.
  std::size_t min_samples = 200;
};

/// One shared warm-up shape for the three axes, the paper's reading of its Figs 7-9 ("the three
/// axes follow basically the same trend"): bias_k(x) = mean_k + gain_k s(x), with s a cubic.
struct SharedShapeFit {
  Status status = Status::ok;
  Cubic shape;  ///< s(x), unit gain
  Eigen::Vector3d gain = Eigen::Vector3d::Zero();
  Eigen::Vector3d rms_residual = Eigen::Vector3d::Zero();  ///< per axis, against the bin means
};

/// The binned accelerometer error of an IMU at rest, accumulated sample by sample: the output
/// (corrected by the `known` accelerometer triad) less the specific force it must sense and less
/// the `known` eq. 15/16 compensation, summed in bins of
/// the argument. A calibration that runs for hours feeds it as the samples come, and can save
/// and restore its bins (a resumed calibration).
class BiasBins {
 public:
  /// Sums of one bin.
  struct Bin {
    std::size_t count = 0;
    double argument_sum = 0.0;
    Eigen::Vector3d error_sum = Eigen::Vector3d::Zero();
  };

  explicit BiasBins(CalibrationArgument argument, const CalibrationBinning& binning = {});

  /// Adds samples of a record at rest, taken `interval_s` apart, with the chamber air at
  /// `air_c`. Status::non_finite for a NaN or infinite value (nothing of that sample is added),
  /// invalid_config for a bad interval.
  Status add(std::span<const ImuSample> samples, double interval_s,
             const Eigen::Vector3d& specific_force_b, const ImuCompensation& known, double air_c);
  /// Adds a bin's sums (restoring saved bins); its key is the bin of its mean argument.
  void add_bin(const Bin& bin);
  /// The bins by key (argument / width, rounded).
  const std::map<long long, Bin>& bins() const noexcept { return bins_; }
  /// A cubic per axis through the means of the bins with at least binning.min_samples. With
  /// the rise above the air as argument, each cubic is shifted to be zero at its x_max: eq. 16
  /// is the warm-up relative to the warm state, whose level eq. 15 already models.
  AxisFits fit() const;
  /// The shared shape through the same bin means: the first singular vector of the centred
  /// means, then a cubic through it (zero at x_max like fit()).
  SharedShapeFit fit_shared_shape() const;

 private:
  // The bin means that fit() and fit_shared_shape() use.
  void means(std::vector<double>& x, std::array<std::vector<double>, 3>& y) const;
  CalibrationArgument argument_;
  CalibrationBinning binning_;
  std::map<long long, Bin> bins_;
};

/// Fits the accelerometer error of whole records at rest (BiasBins over each record, then
/// fit()). Binning gives every temperature the same weight, however long the record dwelt
/// there (a warm-up rises fast and settles slowly).
AxisFits fit_accel_bias(std::span<const CalibrationRecord> records, CalibrationArgument argument,
                        const ImuCompensation& known, const CalibrationBinning& binning = {});

/// The bias the compensation predicts at a sensor temperature with the chamber air at `air_c`;
/// the slope part only when `slope` [m/s^2].
Eigen::Vector3d predicted_bias(const ImuCompensation& c, double temp_c, double air_c,
                               bool slope = true);

/// Corrects every sample by the triads' models, then removes the predicted bias from every
/// velocity increment (bias x sample interval), the eq. 16 part only where slope_use() says it
/// applies to the window. The interval is the mean one of the samples; fewer than two samples
/// are left as they are. Returns the slope use.
SlopeUse compensate(std::span<ImuSample> samples, const ImuCompensation& c, double air_c);

}  // namespace alignment
