#pragma once

#include <string>

#include "reports/report.hpp"

namespace reports {

/// The text of report.json (docs/report-format.md), indented, keys in the documented order;
/// bytes that are not UTF-8 (stored before input was checked) as U+FFFD.
std::string report_json(const CampaignReport& report);

}  // namespace reports
