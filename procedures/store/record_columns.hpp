#pragma once

#include <array>
#include <span>

#include "procedures/records.hpp"
#include "procedures/store.hpp"
#include "procedures/store/columns.hpp"

/// The column table of each stored record (columns.hpp): the one place a record's fields meet
/// their columns. A column added after version 4 gets its ALTER TABLE from its `since`
/// (schema.cpp); the columns of versions 1 to 4 are in their released migrations, which
/// tests/procedures/store_test.cpp checks against these tables.
namespace procedures::store {

inline constexpr std::array campaign_keys{"id"};
inline constexpr std::array campaign_columns{
    column<&CampaignRecord::name>("name", "TEXT NOT NULL"),
    column<&CampaignRecord::file>("file", "TEXT NOT NULL"),
    column<&CampaignRecord::text>("text", "TEXT NOT NULL"),
    column<&CampaignRecord::bench_file>("bench_file", "TEXT NOT NULL"),
    column<&CampaignRecord::imu_serial>("imu_serial", "TEXT NOT NULL"),
    column<&CampaignRecord::state>("state", "TEXT NOT NULL"),
    column<&CampaignRecord::message>("message", "TEXT NOT NULL"),
    column<&CampaignRecord::created_utc>("created_utc", "TEXT NOT NULL"),
    column<&CampaignRecord::bench_duration_s>("bench_duration_s", "ANY"),
    column<&CampaignRecord::wall_duration_s>("wall_duration_s", "ANY"),
    column<&CampaignRecord::framed>("framed", "INTEGER", 5),
    column<&CampaignRecord::imu_base_id>("imu_base_id", "INTEGER", 5),
    column<&CampaignRecord::imu_extended>("imu_extended", "INTEGER", 5),
    column<&CampaignRecord::imu_fd>("imu_fd", "INTEGER", 5),
    column<&CampaignRecord::imu_rate_hz>("imu_rate_hz", "ANY", 5),
    column<&CampaignRecord::accuracy_deg>("accuracy_deg", "ANY", 5),
    column<&CampaignRecord::latitude_deg>("latitude_deg", "ANY", 5),
    column<&CampaignRecord::height_m>("height_m", "ANY", 5),
    column<&CampaignRecord::software_version>("software_version", "TEXT", 6),
};
inline constexpr Table<CampaignRecord> campaigns_table{"campaigns", campaign_keys,
                                                       campaign_columns};

inline constexpr std::array step_keys{"campaign_id"};
inline constexpr std::array step_columns{
    column<&StepRecord::index>("step_index", "INTEGER NOT NULL"),
    column<&StepRecord::name>("name", "TEXT NOT NULL"),
    column<&StepRecord::kind>("kind", "TEXT NOT NULL"),
    column<&StepRecord::total_trials>("total_trials", "INTEGER NOT NULL"),
    column<&StepRecord::done_trials>("done_trials", "INTEGER NOT NULL"),
    column<&StepRecord::done>("done", "INTEGER NOT NULL"),
    column<&StepRecord::table>("table_name", "TEXT", 5),
    column<&StepRecord::start>("start", "TEXT", 5),
    column<&StepRecord::compensation>("compensation", "TEXT", 5),
    element<&StepRecord::position_deg, 0>("outer_deg", "ANY", 5),
    element<&StepRecord::position_deg, 1>("middle_deg", "ANY", 5),
    element<&StepRecord::position_deg, 2>("inner_deg", "ANY", 5),
    column<&StepRecord::temperatures_c>("temperatures_c", "TEXT", 5),
    column<&StepRecord::starts_per_temperature>("starts_per_temperature", "INTEGER", 5),
    column<&StepRecord::record_s>("record_s", "ANY", 5),
    column<&StepRecord::verdicts>("verdicts", "TEXT", 5),
};
inline constexpr Table<StepRecord> steps_table{"steps", step_keys, step_columns};

inline constexpr std::array trial_keys{"id"};
inline constexpr std::array trial_columns{
    column<&TrialRecord::campaign_id>("campaign_id", "INTEGER NOT NULL"),
    column<&TrialRecord::step_index>("step_index", "INTEGER NOT NULL"),
    column<&TrialRecord::trial_index>("trial_index", "INTEGER NOT NULL"),
    column<&TrialRecord::step_name>("step_name", "TEXT NOT NULL"),
    column<&TrialRecord::start>("start", "TEXT NOT NULL"),
    column<&TrialRecord::outcome>("outcome", "TEXT NOT NULL"),
    column<&TrialRecord::message>("message", "TEXT NOT NULL"),
    element<&TrialRecord::position_deg, 0>("outer_deg", "ANY"),
    element<&TrialRecord::position_deg, 1>("middle_deg", "ANY"),
    element<&TrialRecord::position_deg, 2>("inner_deg", "ANY"),
    column<&TrialRecord::truth_heading_deg>("truth_heading_deg", "ANY"),
    column<&TrialRecord::truth_pitch_deg>("truth_pitch_deg", "ANY"),
    column<&TrialRecord::truth_roll_deg>("truth_roll_deg", "ANY"),
    column<&TrialRecord::power_on_temp_c>("power_on_temp_c", "ANY"),
    column<&TrialRecord::start_temp_c>("start_temp_c", "ANY"),
    column<&TrialRecord::end_temp_c>("end_temp_c", "ANY"),
    column<&TrialRecord::chamber_temp_c>("chamber_temp_c", "ANY"),
    column<&TrialRecord::samples>("samples", "INTEGER NOT NULL"),
    column<&TrialRecord::lost_samples>("lost_samples", "INTEGER NOT NULL"),
    column<&TrialRecord::crc_errors>("crc_errors", "INTEGER NOT NULL"),
    column<&TrialRecord::malformed_frames>("malformed_frames", "INTEGER NOT NULL"),
    column<&TrialRecord::recording>("recording", "TEXT NOT NULL"),
    column<&TrialRecord::bench_start_s>("bench_start_s", "ANY"), field < TrialRecord,
    [](auto& t) -> auto& {return t.power_history.intervals_s;
}  // namespace procedures::store
> ("power_history", "TEXT", 9),
}
;
inline constexpr Table<TrialRecord> trials_table{"trials", trial_keys, trial_columns};

inline constexpr std::array alignment_keys{"trial_id", "alignment_index"};
inline constexpr std::array alignment_columns{
    column<&AlignmentRecord::compensation>("compensation", "TEXT NOT NULL"),
    column<&AlignmentRecord::outcome>("outcome", "TEXT NOT NULL"),
    column<&AlignmentRecord::message>("message", "TEXT NOT NULL"),
    column<&AlignmentRecord::heading_deg>("heading_deg", "ANY"),
    column<&AlignmentRecord::pitch_deg>("pitch_deg", "ANY"),
    column<&AlignmentRecord::roll_deg>("roll_deg", "ANY"),
    column<&AlignmentRecord::heading_sigma_deg>("heading_sigma_deg", "ANY"),
    column<&AlignmentRecord::pitch_sigma_deg>("pitch_sigma_deg", "ANY"),
    column<&AlignmentRecord::roll_sigma_deg>("roll_sigma_deg", "ANY"),
    column<&AlignmentRecord::heading_error_deg>("heading_error_deg", "ANY"),
    column<&AlignmentRecord::pitch_error_deg>("pitch_error_deg", "ANY"),
    column<&AlignmentRecord::roll_error_deg>("roll_error_deg", "ANY"),
    column<&AlignmentRecord::slope_indicator_deg>("slope_indicator_deg", "ANY"),
    column<&AlignmentRecord::slope_indicator_sigma_deg>("slope_indicator_sigma_deg", "ANY", 4),
    column<&AlignmentRecord::note>("note", "TEXT NOT NULL DEFAULT ''", 4),
    reference<&AlignmentRecord::temperature_set_id>("temperature_set_id",
                                                    "INTEGER REFERENCES coefficient_sets (id)", 5),
    reference<&AlignmentRecord::slope_set_id>("slope_set_id",
                                              "INTEGER REFERENCES coefficient_sets (id)", 5),
    reference<&AlignmentRecord::accel_triad_set_id>("accel_triad_set_id",
                                                    "INTEGER REFERENCES coefficient_sets (id)", 7),
    reference<&AlignmentRecord::gyro_triad_set_id>("gyro_triad_set_id",
                                                   "INTEGER REFERENCES coefficient_sets (id)", 7),
    column<&AlignmentRecord::slope_use>("slope_use", "TEXT NOT NULL DEFAULT 'no-set'", 9),
};
inline constexpr Table<AlignmentRecord> alignments_table{"alignments", alignment_keys,
                                                         alignment_columns};

inline constexpr std::array calibration_point_keys{"campaign_id", "step_index", "record",
                                                   "point_index"};
inline constexpr std::array calibration_point_columns{
    // Named when every argument was a temperature: it holds CalibrationPoint::argument.
    column<&CalibrationPoint::argument>("argument_c", "ANY"),
    element<&CalibrationPoint::bias, 0>("bias_x_mps2", "ANY"),
    element<&CalibrationPoint::bias, 1>("bias_y_mps2", "ANY"),
    element<&CalibrationPoint::bias, 2>("bias_z_mps2", "ANY"),
    column<&CalibrationPoint::samples>("samples", "INTEGER NOT NULL"),
};
inline constexpr Table<CalibrationPoint> calibration_points_table{
    "calibration_points", calibration_point_keys, calibration_point_columns};

inline constexpr std::array calibration_record_keys{"campaign_id", "step_index", "record"};
inline constexpr std::array calibration_record_columns{
    field < CalibrationRecordInfo, [](auto& r) -> auto& {return r.power_history.intervals_s;
}
> ("power_history", "TEXT", 9),
    column<&CalibrationRecordInfo::power_on_temp_c>("power_on_temp_c", "ANY", 9),
}
;
inline constexpr Table<CalibrationRecordInfo> calibration_records_table{
    "calibration_records", calibration_record_keys, calibration_record_columns};

inline constexpr std::array coefficient_set_keys{"id"};
inline constexpr std::array coefficient_set_columns{
    column<&CoefficientSet::imu_serial>("imu_serial", "TEXT NOT NULL"),
    column<&CoefficientSet::kind>("kind", "TEXT NOT NULL"),
    reference<&CoefficientSet::campaign_id>("campaign_id", "INTEGER"),
    column<&CoefficientSet::source>("source", "TEXT NOT NULL"),
    column<&CoefficientSet::created_utc>("created_utc", "TEXT NOT NULL"),
    column<&CoefficientSet::air_min_c>("air_min_c", "ANY", 4),
    column<&CoefficientSet::air_max_c>("air_max_c", "ANY", 4), field < CoefficientSet,
    [](auto& s) -> auto& {return s.thermal.on_tau_s;
}
> ("on_tau_s", "ANY", 9), field < CoefficientSet, [](auto& s) -> auto& {
  return s.thermal.off_tau_s;
}
> ("off_tau_s", "ANY", 9), column<&CoefficientSet::ambient_ref_c>("ambient_ref_c", "ANY", 9),
    column<&CoefficientSet::ambient_min_c>("ambient_min_c", "ANY", 9),
    column<&CoefficientSet::ambient_max_c>("ambient_max_c", "ANY", 9),
}
;
inline constexpr Table<CoefficientSet> coefficient_sets_table{
    "coefficient_sets", coefficient_set_keys, coefficient_set_columns};

/// A member of an axis' cubic.
template <auto member>
constexpr Column<AxisCoefficients> cubic(const char* name, const char* declaration) {
  return field < AxisCoefficients, [](auto& a) -> auto& {
    return a.cubic.*member;
  }
  > (name, declaration);
}
/// Coefficient k_i of an axis' cubic.
template <std::size_t i>
constexpr Column<AxisCoefficients> cubic_k(const char* name) {
  return field < AxisCoefficients, [](auto& a) -> auto& {
    return a.cubic.k[i];
  }
  > (name, "ANY");
}

/// A member of an axis' triad row (schema version `since`): 0 in the rows of the sets stored
/// before, which are all cubics.
template <auto member>
constexpr Column<AxisCoefficients> triad(const char* name, int since) {
  return field < AxisCoefficients, [](auto& a) -> auto& {
    return a.triad.*member;
  }
  > (name, "ANY NOT NULL DEFAULT 0", since);
}
/// Element i of an array member of an axis' triad row.
template <auto member, std::size_t i>
constexpr Column<AxisCoefficients> triad_k(const char* name, int since) {
  return field < AxisCoefficients, [](auto& a) -> auto& {
    return (a.triad.*member)[i];
  }
  > (name, "ANY NOT NULL DEFAULT 0", since);
}

inline constexpr std::array axis_keys{"set_id"};
inline constexpr std::array axis_columns{
    column<&AxisCoefficients::axis>("axis", "INTEGER NOT NULL"),
    cubic_k<0>("k0"),
    cubic_k<1>("k1"),
    cubic_k<2>("k2"),
    cubic_k<3>("k3"),
    cubic<&alignment::Cubic::x_min>("x_min_c", "ANY"),
    cubic<&alignment::Cubic::x_max>("x_max_c", "ANY"),
    cubic<&alignment::Cubic::rms_residual>("rms_residual_mps2", "ANY"),
    cubic<&alignment::Cubic::max_residual>("max_residual_mps2", "ANY"),
    cubic<&alignment::Cubic::points>("points", "INTEGER NOT NULL"),
    triad<&TriadRow::bias>("triad_bias", 7),
    triad_k<&TriadRow::k, 0>("triad_k_x", 7),
    triad_k<&TriadRow::k, 1>("triad_k_y", 7),
    triad_k<&TriadRow::k, 2>("triad_k_z", 7),
    triad<&TriadRow::bias_sigma>("triad_bias_sigma", 7),
    triad_k<&TriadRow::k_sigma, 0>("triad_k_x_sigma", 7),
    triad_k<&TriadRow::k_sigma, 1>("triad_k_y_sigma", 7),
    triad_k<&TriadRow::k_sigma, 2>("triad_k_z_sigma", 7),
    triad<&TriadRow::rms_residual>("triad_rms_residual", 7),
    triad<&TriadRow::max_residual>("triad_max_residual", 7),
    element<&AxisCoefficients::ambient_k, 0>("ambient_k1", "ANY NOT NULL DEFAULT 0", 9),
    element<&AxisCoefficients::ambient_k, 1>("ambient_k2", "ANY NOT NULL DEFAULT 0", 9),
    element<&AxisCoefficients::ambient_k, 2>("ambient_k3", "ANY NOT NULL DEFAULT 0", 9),
};
inline constexpr Table<AxisCoefficients> coefficients_table{"coefficients", axis_keys,
                                                            axis_columns};

inline constexpr std::array event_keys{"id", "campaign_id"};
inline constexpr std::array event_columns{
    column<&EventRecord::wall_utc>("wall_utc", "TEXT NOT NULL"),
    column<&EventRecord::bench_time_s>("bench_time_s", "ANY"),
    column<&EventRecord::kind>("kind", "TEXT NOT NULL"),
    column<&EventRecord::message>("message", "TEXT NOT NULL"),
};
inline constexpr Table<EventRecord> events_table{"events", event_keys, event_columns};

inline constexpr std::array monitor_keys{"campaign_id"};
inline constexpr std::array monitor_columns{
    column<&MonitorRecord::step_index>("step_index", "INTEGER NOT NULL"),
    column<&MonitorRecord::bench_time_s>("bench_time_s", "ANY"),
    column<&MonitorRecord::chamber_air_c>("chamber_air_c", "ANY"),
    column<&MonitorRecord::imu_temp_c>("imu_temp_c", "ANY"),
    element<&MonitorRecord::accel_error_mps2, 0>("accel_error_x_mps2", "ANY"),
    element<&MonitorRecord::accel_error_mps2, 1>("accel_error_y_mps2", "ANY"),
    element<&MonitorRecord::accel_error_mps2, 2>("accel_error_z_mps2", "ANY"),
    column<&MonitorRecord::samples>("samples", "INTEGER NOT NULL"),
    element<&MonitorRecord::position_deg, 0>("outer_deg", "ANY"),
    element<&MonitorRecord::position_deg, 1>("middle_deg", "ANY"),
    element<&MonitorRecord::position_deg, 2>("inner_deg", "ANY"),
};
inline constexpr Table<MonitorRecord> monitor_table{"monitor", monitor_keys, monitor_columns};

}  // namespace procedures::store
