#include "reports/report_csv.hpp"

#include <charconv>
#include <cmath>
#include <iterator>
#include <string_view>

#include "devices/text.hpp"

namespace reports {
namespace {

// Shortest text that reads back as the same double; empty for NaN (a cell with no value).
std::string exact(double value) {
  if (std::isnan(value)) return {};
  // 32 chars hold the longest shortest-form double ("-2.2250738585072014e-308" has 24).
  char buffer[32];
  const auto result = std::to_chars(std::begin(buffer), std::end(buffer), value);
  return std::string(buffer, result.ptr);
}

// A CSV field quoted as RFC 4180 asks when it holds a separator, a quote or a line end; bytes
// that are not UTF-8 (stored before input was checked) as U+FFFD.
std::string csv_field(std::string_view raw) {
  std::string text = devices::valid_utf8(raw);
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string field = "\"";
  for (const char c : text) {
    if (c == '"') field += '"';
    field += c;
  }
  field += '"';
  return field;
}

}  // namespace

std::string report_csv(const CampaignReport& report) {
  std::string text =
      "campaign_id,series,table,start,compensation,trial,position_deg,middle_deg,inner_deg,"
      "truth_heading_deg,heading_deg,error_deg,slope_indicator_deg,outcome\n";
  const std::string id = std::to_string(report.campaign.id);
  for (const auto& series : report.series) {
    const std::string lead = id + "," + csv_field(series.name) + "," + csv_field(series.table) +
                             "," + procedures::to_string(series.start) + "," +
                             procedures::to_string(series.compensation) + ",";
    for (const auto& row : series.trials) {
      text += lead + std::to_string(row.trial_index);
      for (const double value :
           {row.position_deg, row.middle_deg, row.inner_deg, row.truth_heading_deg, row.heading_deg,
            row.error_deg, row.slope_indicator_deg}) {
        text += "," + exact(value);
      }
      text += std::string(",") + procedures::to_string(row.outcome) + "\n";
    }
  }
  return text;
}

}  // namespace reports
