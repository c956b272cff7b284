#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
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
  /// What the committed records hold beside their points, by record.
  std::map<std::size_t, CalibrationRecordInfo> info;
  /// The raw recording's file of a record.
  std::function<std::filesystem::path(std::size_t record)> recording;
  /// Commits one record's bin means and its info (called once per record, in order).
  std::function<void(std::size_t record, const std::vector<CalibrationPoint>& points,
                     const CalibrationRecordInfo& info)>
      commit;
};

/// The bin width of a slope calibration record, in time since power-on [s]: the warm-up moves
/// by under 1 % of itself in 2 s (its time constant is hundreds of seconds).
inline constexpr double slope_bin_s = 2.0;

/// How uncertain a cold start's warm-up left may be at its power-on (its soak against the
/// identified unpowered time constant) for the fit to use it [1].
inline constexpr double max_cold_start_uncertainty = 0.05;

/// A stored bin mean as the sums a BiasBins holds (to refit stored points).
alignment::BiasBins::Bin to_bin(const CalibrationPoint& point);

/// The records of an eq. 16 fit from stored points (bins of the time since power-on) and their
/// records' info, in record order; a bin with under half the samples of its record's fullest is
/// left out (the partial bin at a record's end). `leave_out`: a record not included (a
/// leave-one-out fit).
std::vector<alignment::WarmupRecord> warmup_records(
    const std::vector<CalibrationPoint>& points,
    const std::map<std::size_t, CalibrationRecordInfo>& info,
    std::optional<std::size_t> leave_out = std::nullopt,
    std::vector<std::size_t>* record_indices = nullptr);

/// The warm-up left at power-on from which a record counts as a cold start: a soaked unit's.
inline constexpr double cold_start_left = 0.95;

/// One record of a slope calibration left out of the fit and compensated by the fit of the
/// others (the time constants searched again near the set's): what is left of its warm-up.
struct HeldOutRecord {
  std::size_t record = 0;
  double ambient_c = 0.0;    ///< its temperature at power-on [deg C]
  double warmup_left = 0.0;  ///< at its power-on, by the set's constants
  double off_s = 0.0;        ///< the unpowered time before its power-on [s]
  bool cold = false;         ///< at least cold_start_left of its warm-up left
  /// Change over the first window_s after power-on, per body axis [m/s^2]: the weighted
  /// straight-line slope of its bins times window_s, of the residual and of the raw error.
  Eigen::Vector3d residual_ramp = Eigen::Vector3d::Zero();
  Eigen::Vector3d raw_ramp = Eigen::Vector3d::Zero();
  bool fitted = false;  ///< false when the others alone could not be fitted
};

/// The leave-one-out of a slope set's records (warmup_records() of its points and info), in
/// record order.
std::vector<HeldOutRecord> leave_one_out(const std::vector<CalibrationPoint>& points,
                                         const std::map<std::size_t, CalibrationRecordInfo>& info,
                                         const alignment::WarmupCompensation& set, double window_s);

/// Records in a calibration step: one per profile set point, or one per cold start.
std::size_t record_count(const TemperatureCalibrationStep& step) noexcept;
std::size_t record_count(const SlopeCalibrationStep& step) noexcept;

/// Runs the records of an eq. 15 calibration not yet done and fits the cubics from all of them,
/// to the accelerometers as `accel_triad` corrects them (the IMU's latest triad, if any).
/// \throws std::runtime_error when a fit fails (too narrow a temperature range, bad data).
CoefficientSet calibrate_temperature(Bench& bench, const TemperatureCalibrationStep& step,
                                     const std::optional<alignment::SensorModel>& accel_triad,
                                     CalibrationRecords& records);

/// Runs the cold starts and restarts of an eq. 16 calibration not yet done and fits eq. 16 to
/// the error left after `temperature` (its accelerometer triad and eq. 15): the inner state's
/// time constants and the cubics in the warm-up left (alignment::fit_warmup). \throws
/// std::runtime_error when a fit fails or a cold start was not soaked long enough.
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
