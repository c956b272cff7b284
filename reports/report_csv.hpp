#pragma once

#include <string>

#include "reports/report.hpp"

namespace reports {

/// The text of report.csv (docs/report-format.md): one row per trial and series, every number
/// in the shortest form that reads back as the same double.
std::string report_csv(const CampaignReport& report);

}  // namespace reports
