#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "alignment/imu_sample.hpp"
#include "procedures/campaign.hpp"
#include "procedures/records.hpp"
#include "procedures/store.hpp"
#include "procedures/verdict.hpp"
#include "reports/characterisation.hpp"

/// Campaign reports: the paper-style tables (docs/report-format.md) from the store, as
/// Markdown, HTML, CSV and JSON. This header is the report's model, its building from the store
/// (report.cpp) and the writing of its files (write_report.cpp).
namespace reports {

/// The statistics and verdicts of series (procedures/verdict.hpp), as the reports name them.
using procedures::error_statistics;
using procedures::ErrorStatistics;
using procedures::series_verdict;

/// One trial's row in a series. The alignment's values (heading, error, slope indicator) are
/// NaN when the trial has no alignment with the series' compensation set (a trial that ended
/// in ERROR before it could align).
struct TrialRow {
  std::size_t trial_index = 0;  ///< 0-based within the step, as stored
  double position_deg = 0.0;    ///< commanded outer axis (the table's heading)
  double middle_deg = 0.0;
  double inner_deg = 0.0;
  double truth_heading_deg = 0.0;
  double heading_deg = 0.0;
  double error_deg = 0.0;  ///< heading - truth, wrapped into (-180, 180]
  double slope_indicator_deg = 0.0;
  double slope_indicator_sigma_deg = 0.0;  ///< its 1-sigma; 0 when not stored (older stores)
  /// Flagged: a compensated start whose indicator is still beyond 3 sigma (a ramp left).
  bool ramp_left = false;
  std::string note;  ///< what the compensation did not apply (AlignmentRecord::note)
  /// Eq. 16's verdict for the window (AlignmentRecord::slope_use).
  alignment::SlopeUse slope_use = alignment::SlopeUse::no_set;
  /// The alignment's outcome; the trial's when the trial is ERROR or ABORTED (a data fault
  /// voids every alignment of its window); ERROR for a PASS or FAIL trial with no alignment
  /// with this set (it was not made).
  procedures::Outcome outcome = procedures::Outcome::pass;
};

/// One series with one compensation set: its trials and their statistics (PASS rows only).
struct SeriesReport {
  std::string name;   ///< the step's name
  std::string table;  ///< the report table it is shown in (SeriesStep::table, else `name`)
  procedures::Start start = procedures::Start::warm;
  procedures::CompensationSet compensation = procedures::CompensationSet::none;
  std::vector<TrialRow> trials;
  ErrorStatistics statistics;
  /// The verdict the run stored with the step when the series ended; none in an older store.
  std::optional<procedures::Outcome> stored_verdict;
};

/// A series' verdict: as the run judged and stored it (schema version 5), else judged now
/// against `accuracy_deg` (an older store, a results CSV).
procedures::Outcome verdict_of(const SeriesReport& series, double accuracy_deg);

/// How far a calibration's data spread over its whole range, per axis, before and after its
/// own fit is subtracted: max - min of the stored bin means [m/s^2] (the paper's 3.7/8.5/6.5 mg
/// before and about 0.5 mg after eq. 15). For eq. 16 "before" is the warm-up bias left after
/// eq. 15, as it was fitted.
struct CalibrationSpread {
  double before_mps2[3] = {0.0, 0.0, 0.0};
  double after_mps2[3] = {0.0, 0.0, 0.0};
  std::size_t points = 0;  ///< bin means over all axes' range
};

/// One record of a slope calibration (a cold start or a restart) left out of the eq. 16 fit and
/// compensated by the fit of the others: what is left of its warm-up over the alignment window
/// (docs/report-format.md).
struct CrossValidationRow {
  std::size_t record = 0;               ///< the record's index in its step
  bool cold = false;                    ///< a cold start (procedures::cold_start_left)
  double ambient_c = 0.0;               ///< its temperature at power-on [deg C]
  double off_s = 0.0;                   ///< unpowered before its power-on [s]
  double warmup_left = 0.0;             ///< at its power-on
  double ramp_ug[3] = {0.0, 0.0, 0.0};  ///< residual change over the window [micro-g]
  double heading_deg = 0.0;             ///< eq. 14 of that ramp at the calibration's position
  double worst_heading_deg = 0.0;       ///< eq. 14 with the horizontal ramp on north (any heading)
  /// A cold start's worst heading over what the other cold starts' turn-on scatter predicts,
  /// the largest z it may have (NaN for a restart, or with no prediction: one cold start per
  /// ambient), and its verdict.
  double z = 0.0;
  double max_z = 0.0;
  procedures::Outcome outcome = procedures::Outcome::pass;
};

/// The leave-one-out check of an eq. 16 fit, and the paper's shared-shape fit beside it.
struct CrossValidation {
  std::vector<CrossValidationRow> rows;
  double window_s = 300.0;  ///< the alignment window the ramps are over [s]
  /// RMS residual of the bins, binned by warm-up left, per axis: one cubic per axis, and one
  /// shared cubic shape with a gain per axis (the paper's "three axes follow basically the same
  /// trend").
  double per_axis_rms_ug[3] = {0.0, 0.0, 0.0};
  double shared_rms_ug[3] = {0.0, 0.0, 0.0};
  bool shared_fitted = false;
  /// The turn-on scatter of the cold starts: the 1-sigma of one horizontal component of their raw
  /// ramps about the mean of their ambient [deg of heading], on `scatter_dof` degrees of
  /// freedom (NaN with none). Each held-out start is judged against the scatter of the others.
  double predicted_sigma_deg = 0.0;
  std::size_t scatter_dof = 0;
  /// RMS over the held-out cold starts of their worst heading [deg].
  double rms_worst_heading_deg = 0.0;
  /// The spread of the records' own levels about their ambient's mean (their turn-on biases),
  /// per axis [micro-g]: how much of one power-on's bias eq. 15's constant term, fitted over one
  /// power-on, may carry into every other start.
  double turn_on_sigma_ug[3] = {0.0, 0.0, 0.0};
  /// PASS when every cold start's z is within max_z and the RMS of their worst headings is
  /// within the IMU's heading accuracy; with no turn-on prediction (one cold start per ambient),
  /// every cold start's worst heading within the accuracy.
  procedures::Outcome verdict = procedures::Outcome::pass;
};

/// The rate at which a healthy calibration's leave-one-out check fails one of its cold starts by
/// chance (for normal turn-on draws): each start's limit is set for this over all of them.
inline constexpr double cross_validation_false_fail = 0.01;

/// The leave-one-out check of a slope set from its calibration step's points and records, the
/// calibration at `position` (the IMU's heading, pitch and roll on the table) at `site`, judged
/// with the IMU's heading accuracy; nothing for a set that is not of the warm-up argument or
/// whose records do not fit.
std::optional<CrossValidation> cross_validate(
    const std::vector<procedures::CalibrationPoint>& points,
    const std::map<std::size_t, procedures::CalibrationRecordInfo>& info,
    const procedures::CoefficientSet& set, const alignment::Euler& position,
    const alignment::Site& site, double accuracy_deg);

/// The accelerometer error through one cold-start alignment window, one-second means since the
/// window's start: raw and with the series' compensation set (docs/report-format.md).
struct ColdStartTrace {
  std::string series;  ///< the step's name
  std::size_t trial_index = 0;
  procedures::CompensationSet compensation = procedures::CompensationSet::none;
  std::vector<double> time_s;
  std::vector<double> raw_mps2[3];          ///< output less its first second's mean
  std::vector<double> compensated_mps2[3];  ///< the same after compensation
};

/// Everything a campaign report shows.
struct CampaignReport {
  procedures::CampaignRecord campaign;
  double accuracy_deg = 0.05;        ///< the IMU's specified heading accuracy (series verdicts)
  std::vector<SeriesReport> series;  ///< in step order, then compensation order
  std::vector<procedures::CoefficientSet> calibrations;
  /// calibrations[i]'s spread, when the campaign fitted it (its points are in the store).
  std::vector<std::optional<CalibrationSpread>> spreads;
  /// calibrations[i]'s leave-one-out check, for a slope set the campaign fitted when the report
  /// had the campaign file and the site.
  std::vector<std::optional<CrossValidation>> cross_validations;
  std::vector<procedures::EventRecord> events;
  std::vector<procedures::MonitorRecord> monitor;
  /// The steps' names by index (monitor records name their step by index).
  std::vector<std::string> step_names;
  std::vector<ColdStartTrace> cold_starts;
  /// The IMU characterisation (docs/characterisation.md): the figures of every static record,
  /// and the turn-on repeatability of every warm series, from their recordings (both need the
  /// campaign's directory, the IMU's framing and the site). The triads are in `calibrations`.
  std::vector<StaticRecordReport> static_records;
  std::vector<RepeatabilityReport> repeatability;
  /// What the store did not keep that the report needed, and what it did instead (a campaign
  /// of a store older than schema version 5); empty for a campaign that stored everything.
  std::vector<std::string> missing;
};

/// What a report reads besides the store.
struct ReportSources {
  /// The loaded campaign file: each series' table name, start and compensation list (see
  /// build_report).
  const procedures::Campaign* campaign = nullptr;
  /// The campaign's directory (its recordings are in DIR/recordings/) and how they are framed:
  /// without both, the report has no cold-start traces.
  std::filesystem::path dir{};
  const procedures::ImuSetup* imu = nullptr;
  double accuracy_deg = 0.05;  ///< CampaignReport::accuracy_deg
  /// The bench's site, for eq. 14 in the slope calibration's cross-validation.
  std::optional<alignment::Site> site{};
};

/// The IMU's framing and rate as the campaign stored them (schema version 5), enough to decode
/// its recordings; nothing for a campaign of an older store.
std::optional<procedures::ImuSetup> stored_imu(const procedures::CampaignRecord& campaign);

/// Builds the report of a stored campaign. What the run stored of its bench (the IMU's framing
/// and rate, the heading accuracy, the site) and of its steps (each series' table, start and
/// compensation list; a slope calibration's cross-validation inputs) comes before `sources`,
/// which serve only a campaign of an older store (said in CampaignReport::missing). The
/// verdicts are judged against the accuracy stored at run time. Each `series` and `align` step (an
/// align step is a series of one) gives one series per compensation set, in step order and then in
/// the order of the step's `compensation` list; sets found only in the stored alignments follow, in
/// the order they first appear. `sources.campaign`, the loaded campaign file, if the caller has it,
/// gives each series' table name, start and compensation list (matched by step name). Without it
/// (or for a step it does not hold) the table is the step's name and the rest comes from the stored
/// trials, so a step with no stored trial yet is left out. Cold-start traces come from the
/// recordings of the PASS cold trials of each cold series, with the compensation of the series'
/// last compensation set: the coefficient sets each alignment recorded (an alignment of an older
/// store recorded none: the IMU's latest, said). \throws std::runtime_error for an unknown campaign
/// id; devices::InputError for a recording that cannot be read.
CampaignReport build_report(const procedures::Store& store, std::int64_t campaign_id,
                            const ReportSources& sources = {});

/// The series of a campaign's `steps` from its `trials` (any set of TrialRecords, as stored or
/// re-aligned), as build_report makes them: `campaign` (may be null) as `sources.campaign`.
std::vector<SeriesReport> build_series(const std::vector<procedures::StepRecord>& steps,
                                       const std::vector<procedures::TrialRecord>& trials,
                                       const procedures::Campaign* campaign);

/// Which of the report files write_report writes: all of them unless told otherwise.
struct ReportFiles {
  bool md = true;    ///< report.md
  bool html = true;  ///< report.html and its figures as figures/ID.svg
  bool csv = true;   ///< report.csv
  bool json = true;  ///< report.json
};

/// Writes DIR/report.md, DIR/report.html (with DIR/figures/*.svg), DIR/report.csv and
/// DIR/report.json (docs/report-format.md), or those of them `files` selects, creating DIR if
/// needed; each is written to a temporary file in its directory, fsync'd, then renamed over the
/// old one, so a reader sees an old or a new file, never a torn one.
/// \return the paths written, in the order md, html, the figures, csv, json.
/// \throws std::runtime_error naming the file on an I/O error.
std::vector<std::filesystem::path> write_report(const CampaignReport& report,
                                                const std::filesystem::path& dir,
                                                ReportFiles files = {});

}  // namespace reports
