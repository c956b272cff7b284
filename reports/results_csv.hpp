#pragma once

#include <filesystem>

#include "reports/report.hpp"

/// Results from elsewhere (another bench, a published table) as a campaign report.
namespace reports {

/// Reads a results CSV (docs/report-format.md, "Results CSV") into a report that tabulates like
/// a campaign's: one SeriesReport per (series, compensation) in order of first appearance, its
/// trials in row order, every row PASS, the statistics from error_statistics.
///
/// The file is a header line naming the columns (any order; `series`, `start`, `position_deg`
/// and `heading_deg` required; `compensation`, `truth_deg` and `table` optional), then one row
/// per trial. Fields are split on every comma and trimmed of spaces and tabs: there is no
/// quoting, so a field cannot hold a comma. Blank lines are skipped.
///
/// The report's campaign is named after the file's stem and has id 0, state `complete`, no
/// calibrations and no events; a row has no slope indicator (NaN) and middle and inner axes of 0.
/// \throws devices::InputError naming the file, "line N, column NAME" and the reason: an
/// unreadable or empty file, a missing, unknown or repeated column, a row with the wrong number
/// of fields, an empty required field, a field that is not a finite number, an unknown start or
/// compensation, a series whose start or table changes, or no rows ("no trials").
CampaignReport read_results_csv(const std::filesystem::path& file);

}  // namespace reports
