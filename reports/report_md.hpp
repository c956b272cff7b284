#pragma once

#include <string>

#include "reports/report.hpp"

namespace reports {

/// The text of report.md (docs/report-format.md): the campaign, the heading accuracy tables per
/// table and compensation set, the calibrations and the events. Text from the store is escaped
/// so that it shows as itself.
std::string report_md(const CampaignReport& report);

}  // namespace reports
