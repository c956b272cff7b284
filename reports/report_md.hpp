#pragma once

#include <string>

#include "reports/report.hpp"

namespace reports {

/// The text of report.md (docs/report-format.md): the campaign, the heading accuracy tables per
/// table and compensation set, the calibrations and the events. Text from the store is escaped
/// so that it shows as itself.
std::string report_md(const CampaignReport& report);

/// A row's heading cell [deg]: the value, marked when the row is not PASS ("12.345 (ERROR)"); the
/// outcome alone when the trial has no alignment with its set.
std::string md_heading_cell(const TrialRow& row);

/// A series' statistics in one cell: "mean ± precision VERDICT" [deg] ("–" for the precision of
/// fewer than two PASS rows), its verdict (verdict_of: as stored, else against `accuracy_deg`).
/// For a series with a PASS row.
std::string md_statistics_cell(const SeriesReport& series, double accuracy_deg);

}  // namespace reports
