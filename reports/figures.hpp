#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "reports/report.hpp"

/// The report's figures (SVG) and its self-contained HTML page (docs/report-format.md).
namespace reports {

/// One figure of a report.
struct Figure {
  std::string id;       ///< file name stem and HTML anchor: letters, digits and '-'
  std::string caption;  ///< what it shows, for the page and for people
  std::string svg;      ///< a standalone SVG document (reports/svg_plot.hpp)
};

/// The figures of a report, in the order the page shows them: the heading error of every trial
/// per table (by series and compensation set); the chamber and IMU temperature through the
/// campaign; per temperature calibration the accelerometer error against time and against the
/// sensor temperature, before and after its fit (the paper's Figs 1-6); per cold series and
/// axis the accelerometer error through each cold-start window, raw and compensated (Figs 7-9).
/// A figure whose data the report does not have is left out.
std::vector<Figure> report_figures(const CampaignReport& report);

/// The report as one HTML page that opens offline: `markdown` (the report.md text) rendered as
/// GitHub-flavoured Markdown (tables) with raw HTML in it suppressed, then `figures` inline,
/// with a print style sheet (A4, tables and figures not split across pages).
std::string report_html(const CampaignReport& report, std::string_view markdown,
                        const std::vector<Figure>& figures);

}  // namespace reports
