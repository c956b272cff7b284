#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alignment/earth.hpp"
#include "alignment/sensor_model.hpp"
#include "procedures/bench.hpp"
#include "procedures/calibration.hpp"
#include "procedures/campaign.hpp"
#include "procedures/records.hpp"

/// The IMU characterisation steps (docs/characterisation.md): the triads' multi-position and
/// rate calibrations, and the long static record. Like the accelerometer calibrations, each is a
/// sequence of records committed one by one (a position, a rate run, the record), so an
/// interrupted step resumes at its first missing record.
namespace procedures {

/// Records of a step: its positions, its six rate runs (three orientations, both directions),
/// or the one static record.
std::size_t record_count(const MultipositionCalibrationStep& step) noexcept;
std::size_t record_count(const RateCalibrationStep& step) noexcept;
std::size_t record_count(const StaticRecordStep& step) noexcept;

/// The table position of a rate run, and its direction (+1, -1): runs go orientation by
/// orientation of rate_scheme(), positive first.
Position rate_run_position(std::size_t run);
double rate_run_sign(std::size_t run);

/// What the triad must sense at `position` at rest: the specific force [m/s^2] C_n^b g^n.
Eigen::Vector3d specific_force_at(const Position& position, const alignment::Site& site);
/// The mean angular rate a gyro triad senses over whole turns of the outer axis at `rate`
/// [rad/s] from `position` [rad/s, body axes]: the table rate about the body axis that is up,
/// plus the vertical Earth rate along it; the horizontal Earth rate turns and averages out.
Eigen::Vector3d turning_rate_at(const Position& position, double rate, const alignment::Site& site);

/// How far a record's mean input may be from its nominal one, in magnitude, before the record
/// is refused as not made where it should be: a static position's specific force from g
/// (1e-3 g, twenty times the largest scale factor and misalignment a navigation-grade triad
/// has, k ~ 5e-5) and its rate from the Earth rate (1 deg/h, a hundred times such a gyro's
/// bias: a table creeping at 3e-4 deg/s); a rate run's rate from the table's, relative (1e-3).
inline constexpr double max_static_force_error_g = 1e-3;
inline constexpr double max_static_rate_error_dph = 1.0;
inline constexpr double max_rate_run_error = 1e-3;

/// Why a record's mean `measured` input is not its `nominal` one, beyond `tolerance` in
/// magnitude ("the mean specific force is 0.5 m/s^2 from the 9.79 m/s^2 expected: the base
/// moved"); empty when it is within. `what` names the input ("specific force", "rate").
std::string input_fault(const Eigen::Vector3d& measured, const Eigen::Vector3d& nominal,
                        double tolerance, const char* what, const char* unit, double unit_scale);

/// The observations of a triad calibration from its stored points (one per record, `bias` the
/// mean error against the record's nominal truth): truth and measured = truth + error.
std::vector<alignment::SensorObservation> multiposition_observations(
    const MultipositionCalibrationStep& step, std::span<const CalibrationPoint> points,
    const alignment::Site& site);
std::vector<alignment::SensorObservation> rate_observations(
    const RateCalibrationStep& step, std::span<const CalibrationPoint> points,
    const alignment::Site& site);

/// The coefficient set of a triad fit; its sigmas are the fit's scaled by the residuals
/// (sqrt(chi2 per degree of freedom)): a record's mean carries slow drifts between records (and,
/// in a rate run, the turning Earth rate) that no sample scatter measures.
/// \throws std::runtime_error naming the step when the fit failed (too few positions, a
/// degenerate scheme).
CoefficientSet triad_set(const alignment::SensorFit& fit, CoefficientKind kind,
                         const std::string& imu_serial, const std::string& step_name);

/// Runs the positions not yet done of a multi-position calibration (IMU powered and warm at
/// the step's chamber set point), then fits the accelerometer triad from all of them.
/// \throws std::runtime_error when the fit fails or a position's data are not finite.
CoefficientSet calibrate_multiposition(Bench& bench, const MultipositionCalibrationStep& step,
                                       CalibrationRecords& records);

/// Runs the rate runs not yet done (whole turns of the outer axis at +-rate with z, y and x up),
/// then fits the gyro triad from all of them. \throws std::runtime_error when the fit fails,
/// the table does not reach its rate, or a run's data are not finite.
CoefficientSet calibrate_rate(Bench& bench, const RateCalibrationStep& step,
                              CalibrationRecords& records);

/// Records the static record (once: a resumed step that has it does nothing): cold, from
/// power-on after the unpowered soak; warm, after the preheat. Its point is the record's mean
/// accelerometer error; the figures (Allan deviation, bias stability, warm-up) come from its
/// recording (reports/characterisation.hpp).
void run_static_record(Bench& bench, const StaticRecordStep& step, CalibrationRecords& records);

}  // namespace procedures
