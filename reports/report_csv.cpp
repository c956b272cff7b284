#include "reports/report_csv.hpp"

#include "reports/format.hpp"

namespace reports {

std::string report_csv(const CampaignReport& report) {
  std::string text =
      "campaign_id,series,table,start,compensation,trial,position_deg,middle_deg,inner_deg,"
      "truth_heading_deg,heading_deg,error_deg,slope_indicator_deg,outcome,slope_use\n";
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
      text += std::string(",") + procedures::to_string(row.outcome) + "," +
              procedures::to_string(row.slope_use) + "\n";
    }
  }
  return text;
}

}  // namespace reports
