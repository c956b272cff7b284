#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "procedures/campaign.hpp"
#include "procedures/records.hpp"
#include "procedures/store.hpp"

/// Campaign reports: the paper-style tables (docs/report-format.md) from the store, as
/// Markdown, CSV and JSON.
namespace reports {

/// Mean, precision and max |error| of a set of heading errors [deg].
struct ErrorStatistics {
  std::size_t n = 0;
  double mean_deg = 0.0;
  double precision_deg = 0.0;  ///< sample standard deviation (n - 1); 0 for n < 2
  double max_abs_deg = 0.0;
};
/// The statistics of `errors_deg`.
ErrorStatistics error_statistics(std::span<const double> errors_deg);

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
};

/// Everything a campaign report shows.
struct CampaignReport {
  procedures::CampaignRecord campaign;
  std::vector<SeriesReport> series;  ///< in step order, then compensation order
  std::vector<procedures::CoefficientSet> calibrations;
  std::vector<procedures::EventRecord> events;
};

/// Builds the report of a stored campaign. Each `series` and `align` step (an align step is a
/// series of one) gives one series per compensation set, in step order and then in the order
/// of the step's `compensation` list; sets found only in the stored alignments follow, in the
/// order they first appear.
/// \param campaign the loaded campaign file, if the caller has it: it gives each series' table
/// name, start and compensation list (matched by step name). Without it (or for a step it does
/// not hold) the table is the step's name and the rest comes from the stored trials, so a step
/// with no stored trial yet is left out.
/// \throws std::runtime_error for an unknown campaign id.
CampaignReport build_report(const procedures::Store& store, std::int64_t campaign_id,
                            const procedures::Campaign* campaign = nullptr);

/// Which of the three report files write_report writes: all of them unless told otherwise.
struct ReportFiles {
  bool md = true;    ///< report.md
  bool csv = true;   ///< report.csv
  bool json = true;  ///< report.json
};

/// Writes DIR/report.md, DIR/report.csv and DIR/report.json (docs/report-format.md), or those
/// of them `files` selects, creating DIR if needed; each is written to a temporary file in DIR,
/// fsync'd, then renamed over the old one, so a reader sees an old or a new file, never a torn
/// one.
/// \return the paths written, in the order md, csv, json.
/// \throws std::runtime_error naming the file on an I/O error.
std::vector<std::filesystem::path> write_report(const CampaignReport& report,
                                                const std::filesystem::path& dir,
                                                ReportFiles files = {});

}  // namespace reports
