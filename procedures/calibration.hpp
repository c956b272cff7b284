#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <vector>

#include "alignment/compensation.hpp"
#include "procedures/bench.hpp"
#include "procedures/campaign.hpp"
#include "procedures/records.hpp"
#include "procedures/store.hpp"

/// The accelerometer calibrations: eq. 15 from a chamber profile, eq. 16 from cold starts. Each
/// is a sequence of records (a segment of the profile, a cold start) whose binned errors are
/// committed one by one, so an interrupted calibration resumes at its first missing record.
namespace procedures {

/// What a calibration step needs from its runner.
struct CalibrationRecords {
  /// Records are committed in order: those below this one are done (a resumed step).
  std::size_t committed = 0;
  /// The bin means of the committed records, any order.
  std::vector<CalibrationPoint> done;
  /// The raw recording's file of a record.
  std::function<std::filesystem::path(std::size_t record)> recording;
  /// Commits one record's bin means (called once per record, in order).
  std::function<void(std::size_t record, const std::vector<CalibrationPoint>& points)> commit;
};

/// How far from the chamber air a slope calibration's cold start may be at power-on [deg C].
inline constexpr double max_soaked_rise_c = 0.1;

/// A stored bin mean as the sums a BiasBins holds (to refit stored points).
alignment::BiasBins::Bin to_bin(const CalibrationPoint& point);

/// How far below a cold start's highest rise its warm level is taken [deg C]: the bins of its
/// last 0.05 deg C, where under 2 % of its warm-up is left.
inline constexpr double warm_level_band_c = 0.05;

/// The bins of an eq. 16 fit from stored cold starts, each start's own level (the mean of its
/// bins within warm_level_band_c of its highest rise) taken out first: the starts' turn-on
/// biases and the eq. 15 residuals at their chamber temperatures differ by tens of micro-g, and
/// pooled as they are, a bin that only some starts reach would carry their levels as warm-up.
/// `leave_out`: a record whose points are not added (a leave-one-out fit).
alignment::BiasBins slope_bins(const std::vector<CalibrationPoint>& points,
                               std::optional<std::size_t> leave_out = std::nullopt);

/// A cold start's warm level per axis [m/s^2] (see slope_bins), from its own points.
Eigen::Vector3d warm_level(const std::vector<CalibrationPoint>& points, std::size_t record);

/// Records in a calibration step: one per profile set point, or one per cold start.
std::size_t record_count(const TemperatureCalibrationStep& step) noexcept;
std::size_t record_count(const SlopeCalibrationStep& step) noexcept;

/// Runs the records of an eq. 15 calibration not yet done and fits the cubics from all of them,
/// to the accelerometers as `accel_triad` corrects them (the IMU's latest triad, if any).
/// \throws std::runtime_error when a fit fails (too narrow a temperature range, bad data).
CoefficientSet calibrate_temperature(Bench& bench, const TemperatureCalibrationStep& step,
                                     const std::optional<alignment::SensorModel>& accel_triad,
                                     CalibrationRecords& records);

/// Runs the cold starts of an eq. 16 calibration not yet done and fits the cubics of the error
/// left after `temperature` (its accelerometer triad and eq. 15) against the sensor's rise above
/// the chamber air; the set's air domain is the step's chamber temperatures. \throws
/// std::runtime_error when a fit fails.
CoefficientSet calibrate_slope(Bench& bench, const SlopeCalibrationStep& step,
                               const alignment::ImuCompensation& temperature,
                               CalibrationRecords& records);

/// The `source` of the coefficient set a calibration step fits: "step NAME".
std::string step_source(const std::string& step_name);

/// The coefficient set of a fit (the IMU's serial, the kind, the three axes, step_source()).
/// \throws std::runtime_error naming the step and the axis when a fit failed.
CoefficientSet coefficient_set(const alignment::AxisFits& fits, CoefficientKind kind,
                               const std::string& imu_serial, const std::string& step_name);

}  // namespace procedures
