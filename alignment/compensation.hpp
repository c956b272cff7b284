#pragma once

#include <array>
#include <cstddef>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "alignment/cubic.hpp"
#include "alignment/imu_sample.hpp"
#include "alignment/sensor_model.hpp"
#include "alignment/status.hpp"
#include "alignment/warmup.hpp"

namespace alignment {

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
  /// Eq. 16: the warm-up (slope) bias left after eq. 15 against the warm-up left
  /// (alignment/warmup.hpp).
  std::optional<WarmupCompensation> slope;
};

/// An IMU at rest at a known attitude, recorded for a calibration.
struct CalibrationRecord {
  std::span<const ImuSample> samples;
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();  ///< what it must sense, C_n^b g^n
};

/// What a calibration fits its cubics against.
enum class CalibrationArgument {
  temperature,          ///< eq. 15: the sensor temperature [deg C]
  time_since_power_on,  ///< eq. 16's records: the sample's time since power-on [s]
};

/// Per-axis cubic fits of an accelerometer calibration.
struct AxisFits {
  Status status = Status::ok;  ///< the first axis's failure, if any
  std::array<CubicFit, 3> axes;
};

/// How a calibration bins its data.
struct CalibrationBinning {
  double width = 0.01;  ///< bin width, in the argument's unit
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
/// the `known` eq. 15 compensation, summed in bins of the argument. A calibration that runs for
/// hours feeds it as the samples come, and can save and restore its bins (a resumed calibration).
class BiasBins {
 public:
  /// Sums of one bin.
  struct Bin {
    std::size_t count = 0;
    double argument_sum = 0.0;
    Eigen::Vector3d error_sum = Eigen::Vector3d::Zero();
  };

  explicit BiasBins(CalibrationArgument argument, const CalibrationBinning& binning = {});

  /// Adds samples of a record at rest, taken `interval_s` apart. Status::non_finite for a NaN or
  /// infinite value (nothing of that sample is added), invalid_config for a bad interval.
  Status add(std::span<const ImuSample> samples, double interval_s,
             const Eigen::Vector3d& specific_force_b, const ImuCompensation& known);
  /// Adds a bin's sums (restoring saved bins); its key is the bin of its mean argument.
  void add_bin(const Bin& bin);
  /// The bins by key (argument / width, rounded).
  const std::map<long long, Bin>& bins() const noexcept { return bins_; }
  /// The means of the bins with at least binning.min_samples: their arguments and errors.
  void means(std::vector<double>& x, std::array<std::vector<double>, 3>& y) const;
  /// A cubic per axis through those means.
  AxisFits fit() const;

 private:
  CalibrationArgument argument_;
  CalibrationBinning binning_;
  std::map<long long, Bin> bins_;
};

/// The paper's shared shape through per-axis means y[k] at arguments x: the first singular
/// vector of the centred means, then a cubic through it.
SharedShapeFit fit_shared_shape(std::span<const double> x,
                                const std::array<std::vector<double>, 3>& y);

/// Fits the accelerometer error of whole records at rest (BiasBins over each record, then
/// fit()). Binning gives every temperature the same weight, however long the record dwelt
/// there (a warm-up rises fast and settles slowly).
AxisFits fit_accel_bias(std::span<const CalibrationRecord> records, CalibrationArgument argument,
                        const ImuCompensation& known, const CalibrationBinning& binning = {});

/// The eq. 15 bias the compensation predicts at a sensor temperature [m/s^2].
Eigen::Vector3d temperature_bias(const ImuCompensation& c, double temp_c);

/// Corrects every sample by the triads' models, then removes eq. 15's bias from every velocity
/// increment (bias x sample interval), and eq. 16's when `slope` is given: the window's
/// argument, which slope_use() found applicable. Each sample's warm-up left is the argument's
/// at power-on carried to the sample's time since power-on. The interval is the mean one of the
/// samples; fewer than two samples are left as they are.
void compensate(std::span<ImuSample> samples, const ImuCompensation& c,
                const std::optional<WarmupArgument>& slope = std::nullopt);

}  // namespace alignment
