#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "alignment/compensation.hpp"
#include "procedures/campaign.hpp"

/// What a campaign produces: the records the runner writes to the store and the reports read.
/// Angles in degrees and temperatures in deg C, as they are stored and reported.
namespace procedures {

/// One alignment of a trial's recorded data with one compensation set.
struct AlignmentRecord {
  CompensationSet compensation = CompensationSet::none;
  Outcome outcome = Outcome::pass;
  std::string message;  ///< why, when not PASS
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double heading_sigma_deg = 0.0;  ///< 1-sigma from the filter covariance
  double pitch_sigma_deg = 0.0;
  double roll_sigma_deg = 0.0;
  double heading_error_deg = 0.0;  ///< heading - truth, wrapped into (-180, 180]
  double pitch_error_deg = 0.0;
  double roll_error_deg = 0.0;
  double slope_indicator_deg = 0.0;        ///< fine - analytic heading (docs/alignment.md)
  double slope_indicator_sigma_deg = 0.0;  ///< its 1-sigma from white noise
  /// What the compensation did not do, for a PASS too: "eq. 16 not applied: ..." (empty when
  /// every part of the set was applied).
  std::string note;
  /// Eq. 16's verdict for the window (schema version 9): `applied`, or why not (an alignment
  /// with temperature+slope is then ERROR); no-set for the other sets and for older stores.
  alignment::SlopeUse slope_use = alignment::SlopeUse::no_set;
  /// The stored coefficient sets the alignment was compensated with (CoefficientSet::id): eq. 15
  /// for `temperature` and `temperature+slope`, eq. 16 for `temperature+slope`; 0 for none (and
  /// in stores older than schema version 5, which did not record them).
  std::int64_t temperature_set_id = 0;
  std::int64_t slope_set_id = 0;
  /// The triads it was corrected with first, for `temperature` and `temperature+slope`; 0 for
  /// none (and in stores older than schema version 7).
  std::int64_t accel_triad_set_id = 0;
  std::int64_t gyro_triad_set_id = 0;
};

/// One trial: a recorded alignment window and its alignments, one per compensation set.
struct TrialRecord {
  std::int64_t campaign_id = 0;
  std::size_t step_index = 0;   ///< the step's index in the campaign (after includes)
  std::size_t trial_index = 0;  ///< 0-based within the step
  std::string step_name;
  Start start = Start::warm;
  Outcome outcome = Outcome::pass;  ///< ERROR when no alignment could be made
  std::string message;
  double position_deg[3] = {0.0, 0.0, 0.0};  ///< commanded outer, middle, inner
  /// Truth: heading, pitch and roll of the IMU from the turntable's encoders during the window.
  double truth_heading_deg = 0.0;
  double truth_pitch_deg = 0.0;
  double truth_roll_deg = 0.0;
  double power_on_temp_c = 0.0;  ///< IMU sensor temperature at its power-on
  /// How the bench switched the IMU before that power-on (schema version 9; empty: not known).
  alignment::PowerHistory power_history;
  double start_temp_c = 0.0;  ///< IMU sensor temperature at the window's start and end
  double end_temp_c = 0.0;
  double chamber_temp_c = 0.0;  ///< chamber air at the window's start
  /// Data quality of the window (docs/can-protocol.md).
  std::uint64_t samples = 0;
  std::uint64_t lost_samples = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t malformed_frames = 0;
  std::string recording;       ///< raw candump log: its file name in DIR/recordings/
  double bench_start_s = 0.0;  ///< bench clock at the window's start [s]
  std::vector<AlignmentRecord> alignments;
};

/// One minute of the bench's state: the monitor log, which the report's temperature and
/// accelerometer figures are drawn from. Written by the bench whatever the campaign is doing.
struct MonitorRecord {
  double bench_time_s = 0.0;   ///< bench clock at the minute's end [s]
  double chamber_air_c = 0.0;  ///< chamber air at the minute's end; NaN without a chamber
  std::size_t step_index = 0;  ///< the step the campaign was running
  /// Means over the minute's IMU samples: the sensor temperature [deg C], and the accelerometer
  /// error in body axes [m/s^2], the output less what the IMU senses at rest at the turntable's
  /// attitude (its bias while the turntable stands still); NaN when no sample came (IMU
  /// unpowered) or there is no turntable.
  double imu_temp_c = 0.0;
  double accel_error_mps2[3] = {0.0, 0.0, 0.0};
  std::uint64_t samples = 0;                 ///< IMU samples in the minute
  double position_deg[3] = {0.0, 0.0, 0.0};  ///< turntable encoders (outer, middle, inner)
};

/// One output axis's row of a triad's linear model, measured = bias + (I + k) truth
/// (alignment::SensorModel): its bias, its row of k, their 1-sigma and the fit's residuals.
/// Accelerometers in [m/s^2], gyros in [rad/s]; k dimensionless.
struct TriadRow {
  double bias = 0.0;
  double k[3] = {0.0, 0.0, 0.0};
  double bias_sigma = 0.0;
  double k_sigma[3] = {0.0, 0.0, 0.0};
  double rms_residual = 0.0;
  double max_residual = 0.0;
};

/// One fitted axis of a calibration: its cubic (the eq. 15 and eq. 16 kinds) or its row of the
/// triad model (the triad kinds); the other part stays zero.
struct AxisCoefficients {
  std::size_t axis = 0;  ///< 0 = x, 1 = y, 2 = z (body)
  /// Bias [m/s^2] against the temperature [deg C] (eq. 15) or the warm-up left [1] (eq. 16;
  /// the rise above the chamber air [deg C] in sets stored before schema version 9).
  alignment::Cubic cubic;
  TriadRow triad;  ///< (schema version 7)
  /// Eq. 16: d k_j / d ambient, j = 1..3 (alignment::WarmupCompensation::ambient_k) [m/s^2 per
  /// deg C] (schema version 9).
  double ambient_k[3] = {0.0, 0.0, 0.0};
};

/// A calibration's coefficients for one IMU.
struct CoefficientSet {
  std::int64_t id = 0;  ///< its row in the store (0 before it is stored, or from a file)
  std::string imu_serial;
  CoefficientKind kind = CoefficientKind::temperature;
  std::int64_t campaign_id = 0;        ///< 0 when imported
  std::string source;                  ///< "step NAME" (its fitting step), or the imported file
  std::string created_utc;             ///< when the store took it (ISO 8601); empty before
  std::vector<AxisCoefficients> axes;  ///< three, x first
  /// The domain in chamber air of a slope set stored before schema version 9, whose argument was
  /// the rise above the chamber air [deg C]; NaN otherwise. This build does not apply such a set.
  double air_min_c = std::numeric_limits<double>::quiet_NaN();
  double air_max_c = std::numeric_limits<double>::quiet_NaN();
  /// A slope set's thermal time constants and ambients (schema version 9: the warm-up left as
  /// argument, alignment::WarmupCompensation); NaN for other sets and older slope sets.
  alignment::ThermalConstants thermal;
  double ambient_ref_c = std::numeric_limits<double>::quiet_NaN();
  double ambient_min_c = std::numeric_limits<double>::quiet_NaN();
  double ambient_max_c = std::numeric_limits<double>::quiet_NaN();
};

/// The body axes as coefficient files and messages name them, by index.
inline constexpr std::array<const char*, 3> axis_names{"x", "y", "z"};

/// The largest magnitude of an element of a triad's k (scale factor or misalignment) a set may
/// hold: 10 %, two thousand times a navigation-grade triad's (about 5e-5). It keeps I + k
/// strictly diagonally dominant (1 - 0.1 on the diagonal against 2 x 0.1 off it), so always
/// invertible and well conditioned: a singular triad would make every compensated alignment
/// an ERROR.
inline constexpr double max_triad_k = 0.1;

/// Checks that a set is one a fit could have produced: an IMU serial (devices::serial_fault()),
/// each axis once, only finite numbers (a missing axis would leave an accelerometer
/// uncompensated, and a NaN would compensate it with garbage); a cubic's range not empty or
/// reversed (x_min below x_max, as fit_cubic's four distinct arguments make it), its residuals
/// not negative and at least four points; a triad's sigmas and residuals not negative and each
/// element of k within +-max_triad_k; a slope set's air domain, when given, not reversed.
/// \throws std::invalid_argument naming the set, the axis and the value.
void check_coefficients(const CoefficientSet& set);

/// Whether a set is an eq. 16 set of the warm-up argument (schema version 9 on), which this build
/// applies; a slope set of the former argument (the rise above the chamber air) is not.
bool has_warmup_argument(const CoefficientSet& set) noexcept;

/// The eq. 16 compensation of a slope set. \throws std::invalid_argument for another kind, a set
/// without each axis once, or a slope set of the former argument.
alignment::WarmupCompensation warmup_compensation(const CoefficientSet& set);

/// The slope set of an eq. 16 fit.
CoefficientSet slope_coefficient_set(const alignment::WarmupCompensation& w,
                                     const std::string& imu_serial, const std::string& source);

/// Whether sets of `kind` hold a triad model (else cubics).
constexpr bool is_triad(CoefficientKind kind) noexcept {
  return kind == CoefficientKind::accelerometer_triad || kind == CoefficientKind::gyro_triad;
}

/// Whether an accelerometer triad is applied under an eq. 15 set: when there is none, or when
/// the triad was stored before it (a smaller id), since an eq. 15 calibration is fitted over the
/// triad stored before it and a later triad would be applied under cubics that hold its bias.
bool accel_triad_applies(const std::optional<CoefficientSet>& temperature,
                         const CoefficientSet& accel_triad) noexcept;

/// The model of a triad set of `kind`. \throws std::invalid_argument for a set of another kind
/// or without each axis once.
alignment::SensorModel sensor_model(const CoefficientSet& set, CoefficientKind kind);

/// The compensation that the latest stored sets of an IMU make (absent parts stay absent), the
/// accelerometer triad only where accel_triad_applies().
/// \throws std::invalid_argument for a set of another kind or without each axis once.
alignment::ImuCompensation to_compensation(
    const std::optional<CoefficientSet>& temperature, const std::optional<CoefficientSet>& slope,
    const std::optional<CoefficientSet>& accel_triad = std::nullopt,
    const std::optional<CoefficientSet>& gyro_triad = std::nullopt);

}  // namespace procedures
