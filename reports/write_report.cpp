#include <string>
#include <system_error>

#include "devices/atomic_file.hpp"
#include "reports/figures.hpp"
#include "reports/report.hpp"
#include "reports/report_csv.hpp"
#include "reports/report_json.hpp"
#include "reports/report_md.hpp"

namespace reports {

std::vector<std::filesystem::path> write_report(const CampaignReport& report,
                                                const std::filesystem::path& dir,
                                                ReportFiles files) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::system_error(ec.value(), std::generic_category(),
                            "write_report: cannot create the directory '" + dir.string() + "'");
  }
  // Each file is complete before the next starts.
  std::vector<std::filesystem::path> written;
  if (files.md) {
    written.push_back(dir / "report.md");
    devices::write_file_atomically(written.back(), report_md(report), "write_report");
  }
  if (files.html) {
    const std::vector<Figure> figures = report_figures(report);
    written.push_back(dir / "report.html");
    devices::write_file_atomically(written.back(), report_html(report, report_md(report), figures),
                                   "write_report");
    // The figures together: a results CSV may make tens of thousands, one sync for all.
    const std::filesystem::path figure_dir = dir / "figures";
    std::filesystem::create_directories(figure_dir);
    std::vector<devices::FileText> figure_files;
    for (const Figure& figure : figures) {
      written.push_back(figure_dir / (figure.id + ".svg"));
      figure_files.push_back({written.back(), figure.svg});
    }
    devices::write_files_atomically(figure_files, "write_report");
  }
  if (files.csv) {
    written.push_back(dir / "report.csv");
    devices::write_file_atomically(written.back(), report_csv(report), "write_report");
  }
  if (files.json) {
    written.push_back(dir / "report.json");
    devices::write_file_atomically(written.back(), report_json(report), "write_report");
  }
  return written;
}

}  // namespace reports
