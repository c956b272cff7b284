#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "procedures/records.hpp"
#include "procedures/store.hpp"
#include "reports/report.hpp"

/// A stored campaign re-aligned from its recordings with other coefficients (`bench realign`,
/// docs/report-format.md), beside what the store holds; the store is only read.
namespace reports {

/// A campaign's series as stored and as re-aligned with other coefficients, side by side.
struct RealignReport {
  procedures::CampaignRecord campaign;
  std::string coefficients_file;  ///< as given
  /// The sets applied: of each kind, the last in the file for the campaign's IMU (the one an
  /// import would make the latest).
  std::vector<procedures::CoefficientSet> sets;
  double accuracy_deg = 0.05;           ///< the series' verdicts, as CampaignReport::accuracy_deg
  std::vector<SeriesReport> stored;     ///< as build_report shows them
  std::vector<SeriesReport> realigned;  ///< the same series, row for row, re-aligned
  /// Trials re-aligned from their recordings; the others (ERROR or ABORTED, or with no
  /// alignment) keep their stored rows.
  std::size_t trials_realigned = 0;
};

/// Re-aligns every stored trial of a campaign that has alignments from its recording (the first
/// `samples` of sources.dir/recordings/RECORDING, decoded as sources.imu frames it), once per
/// compensation set it was aligned with, through the runner's own path (procedures::align_window:
/// the same compensation, eq. 16's air reference the trial's chamber air, the window and coarse
/// time of its step in `sources.campaign`, the truth stored with the trial), with the sets of
/// `sets` (read from `coefficients_file`) for the campaign's IMU.
/// \throws devices::InputError naming `coefficients_file` when it holds no set for the IMU, and
/// naming a recording that is missing, unreadable or shorter than its trial's window;
/// std::runtime_error for an unknown campaign id; std::invalid_argument without sources.dir,
/// sources.imu, sources.site or sources.campaign.
RealignReport realign_campaign(const procedures::Store& store, std::int64_t campaign_id,
                               const ReportSources& sources,
                               const std::filesystem::path& coefficients_file,
                               const std::vector<procedures::CoefficientSet>& sets);

/// Writes DIR/report.md (each series' statistics with the stored and the given coefficients,
/// then every trial's headings and errors both ways) and DIR/report.csv (one row per trial and
/// series, both ways), creating DIR if needed, each file atomically.
/// \return the paths written. \throws std::runtime_error naming the file on an I/O error.
std::vector<std::filesystem::path> write_realign_report(const RealignReport& report,
                                                        const std::filesystem::path& dir);

}  // namespace reports
