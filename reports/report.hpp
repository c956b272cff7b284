#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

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

/// One trial's row in a series.
struct TrialRow {
  std::size_t trial_index = 0;
  double position_deg = 0.0;  ///< commanded outer axis (the table's heading)
  double middle_deg = 0.0;
  double inner_deg = 0.0;
  double truth_heading_deg = 0.0;
  double heading_deg = 0.0;
  double error_deg = 0.0;
  double slope_indicator_deg = 0.0;
  procedures::Outcome outcome = procedures::Outcome::pass;
};

/// One series with one compensation set: its trials and their statistics (PASS rows only).
struct SeriesReport {
  std::string name;
  std::string table;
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

/// Builds the report of a stored campaign. Series are the `series` steps; `table` names come
/// from the campaign's text. \throws std::runtime_error for an unknown campaign id.
CampaignReport build_report(const procedures::Store& store, std::int64_t campaign_id);

/// Writes DIR/report.md, DIR/report.csv and DIR/report.json (each to a temporary file,
/// fsync'd, then renamed). \throws std::runtime_error naming the file on an I/O error.
void write_report(const CampaignReport& report, const std::filesystem::path& dir);

}  // namespace reports
