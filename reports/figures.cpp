#include "reports/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>

#include <cmark-gfm-core-extensions.h>
#include <cmark-gfm.h>

#include "alignment/units.hpp"
#include "procedures/calibration.hpp"
#include "reports/format.hpp"
#include "reports/svg_plot.hpp"

namespace reports {
namespace {

using procedures::CompensationSet;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();
constexpr const char* axis_names[3] = {"x", "y", "z"};

// m/s^2 in mg, the unit the paper plots accelerometer errors in.
double to_mg(double mps2) {
  return mps2 / (1e-3 * alignment::g0);
}

// An id from free text: lower-case letters and digits, other runs as one '-'.
std::string slug(const std::string& text) {
  std::string id;
  for (const char c : text) {
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (alnum || (c >= 'A' && c <= 'Z')) {
      id += static_cast<char>(alnum ? c : c - 'A' + 'a');
    } else if (!id.empty() && id.back() != '-') {
      id += '-';
    }
  }
  while (!id.empty() && id.back() == '-')
    id.pop_back();
  return id.empty() ? "figure" : id;
}

// Heading error of every trial, one figure per table: by trial number, or by position when the
// table's trials are at several positions (a full circle).
void heading_figures(const CampaignReport& report, std::vector<Figure>& out) {
  // Each table's series in one pass, the table found by its name (a results CSV may hold tens
  // of thousands of tables).
  std::vector<std::vector<const SeriesReport*>> tables;
  std::unordered_map<std::string_view, std::size_t> table_of;
  for (const auto& s : report.series) {
    const auto [it, added] = table_of.try_emplace(s.table, tables.size());
    if (added) tables.emplace_back();
    tables[it->second].push_back(&s);
  }
  for (const auto& members : tables) {
    const std::string& table = members.front()->table;
    std::optional<double> first_position;
    bool by_position = false;
    for (const SeriesReport* s : members) {
      for (const auto& row : s->trials) {
        if (!first_position) first_position = row.position_deg;
        by_position = by_position || row.position_deg != *first_position;
      }
    }
    Plot plot;
    plot.title = "Heading error, " + table;
    plot.x_label = by_position ? "Turntable position (deg)" : "Trial";
    plot.y_label = "Heading error (deg)";
    for (const SeriesReport* series : members) {
      const SeriesReport& s = *series;
      PlotSeries line;
      line.label = s.name + " (" + procedures::to_string(s.start) + "), " +
                   procedures::to_string(s.compensation);
      line.style = PlotSeries::Style::line_and_markers;
      for (const auto& row : s.trials) {
        line.x.push_back(by_position ? row.position_deg : static_cast<double>(row.trial_index + 1));
        // Only PASS rows are results; the others are gaps.
        line.y.push_back(row.outcome == procedures::Outcome::pass ? row.error_deg : nan);
      }
      plot.series.push_back(std::move(line));
    }
    out.push_back(
        {"heading-error-" + slug(table),
         "Heading error of every PASS trial of " + table + ", by series and compensation set.",
         svg(plot)});
  }
}

// The bench time of a monitor record in hours since the log's first record.
double hours_since(const CampaignReport& report, double bench_time_s) {
  return (bench_time_s - report.monitor.front().bench_time_s) / alignment::hour;
}

void temperature_figure(const CampaignReport& report, std::vector<Figure>& out) {
  if (report.monitor.empty()) return;
  Plot plot;
  plot.title = "Chamber and IMU temperature through the campaign";
  plot.x_label = "Bench time since the campaign's start (h)";
  plot.y_label = "Temperature (°C)";
  PlotSeries chamber{"chamber air", {}, {}, PlotSeries::Style::line};
  PlotSeries imu{"IMU sensor (while powered)", {}, {}, PlotSeries::Style::line};
  for (const auto& r : report.monitor) {
    const double h = hours_since(report, r.bench_time_s);
    chamber.x.push_back(h);
    chamber.y.push_back(r.chamber_air_c);
    imu.x.push_back(h);
    imu.y.push_back(r.imu_temp_c);
  }
  plot.series = {std::move(chamber), std::move(imu)};
  out.push_back({"temperatures",
                 "Chamber air and IMU sensor temperature, one-minute values from the monitor log "
                 "(the sensor's only while the IMU is powered).",
                 svg(plot)});
}

// The index of the step that fitted a calibration set, if the report names it.
std::optional<std::size_t> step_of(const CampaignReport& report,
                                   const procedures::CoefficientSet& set) {
  for (std::size_t i = 0; i < report.step_names.size(); ++i) {
    if (set.source == procedures::step_source(report.step_names[i])) return i;
  }
  return std::nullopt;
}

// Eq. 15 calibrations: the accelerometer error of the step's monitor log against time and
// against the sensor temperature, before and after the fit.
void calibration_figures(const CampaignReport& report, std::vector<Figure>& out) {
  for (const auto& set : report.calibrations) {
    if (set.kind != procedures::CoefficientKind::temperature || set.axes.size() != 3) continue;
    const auto step = step_of(report, set);
    if (!step) continue;
    std::vector<const procedures::MonitorRecord*> records;
    for (const auto& r : report.monitor) {
      if (r.step_index == *step && r.samples > 0) records.push_back(&r);
    }
    if (records.empty()) continue;
    const std::string& name = report.step_names[*step];
    for (const bool against_time : {true, false}) {
      for (const bool compensated : {false, true}) {
        Plot plot;
        plot.title = std::string("Accelerometer error during ") + name + ", " +
                     (compensated ? "after eq. 15" : "raw");
        plot.x_label = against_time ? "Bench time since the campaign's start (h)"
                                    : "IMU sensor temperature (°C)";
        plot.y_label = "Accelerometer error (mg)";
        for (const auto& axis : set.axes) {
          PlotSeries line{std::string(axis_names[axis.axis % 3]), {}, {}, PlotSeries::Style::line};
          if (!against_time) line.style = PlotSeries::Style::markers;
          for (const auto* r : records) {
            line.x.push_back(against_time ? hours_since(report, r->bench_time_s) : r->imu_temp_c);
            const double error = r->accel_error_mps2[axis.axis % 3];
            line.y.push_back(to_mg(compensated ? error - axis.cubic(r->imu_temp_c) : error));
          }
          plot.series.push_back(std::move(line));
        }
        out.push_back({slug("calibration-" + name) + (against_time ? "-time" : "-temperature") +
                           (compensated ? "-compensated" : "-raw"),
                       std::string("Accelerometer error (output less gravity at the turntable's "
                                   "attitude), one-minute means, ") +
                           (compensated ? "after the fitted eq. 15 is subtracted" : "raw") +
                           ", against " + (against_time ? "time" : "the sensor temperature") + ".",
                       svg(plot)});
      }
    }
  }
}

// Cold starts: per cold series and axis, every trial's error through the window since its
// first second, raw and compensated.
void cold_start_figures(const CampaignReport& report, std::vector<Figure>& out) {
  std::vector<std::string> series;
  for (const auto& t : report.cold_starts) {
    if (std::find(series.begin(), series.end(), t.series) == series.end()) {
      series.push_back(t.series);
    }
  }
  for (const auto& name : series) {
    for (std::size_t axis = 0; axis < 3; ++axis) {
      Plot plot;
      plot.title =
          "Accelerometer " + std::string(axis_names[axis]) + " during the cold starts of " + name;
      plot.x_label = "Time since the window's start (s)";
      plot.y_label = "Change of the accelerometer error (mg)";
      // Every raw trace first, then every compensated one: the raw ones get the palette's
      // solid colours and the compensated ones the dashed lines that follow.
      CompensationSet set = CompensationSet::none;
      for (const bool compensated : {false, true}) {
        for (const auto& t : report.cold_starts) {
          if (t.series != name) continue;
          set = t.compensation;
          if (compensated && set == CompensationSet::none) continue;
          PlotSeries line{"trial " + std::to_string(t.trial_index + 1) + " " +
                              (compensated ? procedures::to_string(set) : "raw"),
                          t.time_s,
                          {},
                          PlotSeries::Style::line};
          for (const double v : compensated ? t.compensated_mps2[axis] : t.raw_mps2[axis]) {
            line.y.push_back(to_mg(v));
          }
          plot.series.push_back(std::move(line));
        }
      }
      out.push_back({slug("cold-starts-" + name) + "-" + axis_names[axis],
                     "Change of the " + std::string(axis_names[axis]) +
                         " accelerometer's error since the first second of each cold-start "
                         "window of " +
                         name + " (one-second means), raw" +
                         (set == CompensationSet::none
                              ? std::string()
                              : std::string(" and with ") + procedures::to_string(set)) +
                         ": the slope bias the alignment sees.",
                     svg(plot)});
    }
  }
}

// GitHub-flavoured Markdown as HTML, by cmark-gfm with its table extension; raw HTML in the
// text is not passed through (CMARK_OPT_DEFAULT is safe).
std::string markdown_html(std::string_view markdown) {
  cmark_gfm_core_extensions_ensure_registered();
  const std::unique_ptr<cmark_parser, decltype(&cmark_parser_free)> parser(
      cmark_parser_new(CMARK_OPT_DEFAULT), cmark_parser_free);
  cmark_syntax_extension* table = cmark_find_syntax_extension("table");
  if (!parser || table == nullptr ||
      cmark_parser_attach_syntax_extension(parser.get(), table) == 0) {
    throw std::runtime_error("report_html: cmark-gfm has no table extension");
  }
  cmark_parser_feed(parser.get(), markdown.data(), markdown.size());
  const std::unique_ptr<cmark_node, decltype(&cmark_node_free)> document(
      cmark_parser_finish(parser.get()), cmark_node_free);
  char* html = cmark_render_html(document.get(), CMARK_OPT_DEFAULT,
                                 cmark_parser_get_syntax_extensions(parser.get()));
  std::string text(html);
  cmark_get_default_mem_allocator()->free(html);
  return text;
}

// The SVG document without its XML declaration, as HTML embeds it.
std::string_view inline_svg(std::string_view svg) {
  const auto start = svg.find("<svg");
  return start == std::string_view::npos ? svg : svg.substr(start);
}

constexpr const char* style_sheet = R"css(
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 14px; color: #000;
       max-width: 1100px; margin: 1.5em auto; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em; break-inside: avoid; }
th, td { border: 1px solid #888; padding: 2px 6px; }
th { background: #eee; }
td { font-variant-numeric: tabular-nums; }
figure { margin: 1em 0 2em; break-inside: avoid; }
figure svg { width: 100%; max-width: 900px; height: auto; display: block; }
figcaption { font-size: 13px; margin-top: 0.3em; }
.wide { overflow-x: auto; }
@media print {
  @page { size: A4; margin: 15mm; }
  body { max-width: none; margin: 0; font-size: 11px; }
  h2, h3, h4 { break-after: avoid; }
  .wide { overflow: visible; }
}
)css";

// The Allan deviation of one sensor of a static record on log-log axes (log10 of tau and of the
// deviation: the plot's axes are linear), per axis, with the lines of its noise terms read off
// the x axis: the random walk N / sqrt(tau), the bias instability's floor 0.664 B and the rate
// random walk K sqrt(tau / 3), each over the curve's range.
void allan_figure(const StaticRecordReport& record, const SensorUnits& s,
                  const std::vector<alignment::AllanPoint>& adev,
                  const std::array<alignment::NoiseTerms, 3>& terms, std::vector<Figure>& out) {
  if (adev.empty()) return;
  Plot plot;
  plot.title = std::string("Allan deviation, ") + s.name + ", static record " + record.step;
  plot.x_label = "log10 of the cluster time τ (s)";
  plot.y_label = std::string("log10 of the Allan deviation (") + s.adev_unit + ")";
  for (std::size_t axis = 0; axis < 3; ++axis) {
    PlotSeries series;
    series.label = axis_name(axis);
    series.style = PlotSeries::Style::line_and_markers;
    for (const alignment::AllanPoint& p : adev) {
      series.x.push_back(std::log10(p.tau_s));
      series.y.push_back(std::log10(p.adev(static_cast<Eigen::Index>(axis)) / s.adev_scale));
    }
    plot.series.push_back(std::move(series));
  }
  const double tau_first = adev.front().tau_s;
  const double tau_last = adev.back().tau_s;
  const auto line = [&](const std::string& label, const auto& sigma_at) {
    PlotSeries l;
    l.label = label;
    for (const double tau : {tau_first, tau_last}) {
      l.x.push_back(std::log10(tau));
      l.y.push_back(std::log10(sigma_at(tau) / s.adev_scale));
    }
    plot.series.push_back(std::move(l));
  };
  // The x axis' terms (the others' are in the report's table).
  const alignment::NoiseTerms& x = terms[0];
  if (x.random_walk.found) {
    line(std::string("x: ") + s.random_walk + " line",
         [&](double tau) { return x.random_walk.value / std::sqrt(tau); });
  }
  if (x.bias_instability.found) {
    line("x: bias instability floor",
         [&](double) { return alignment::bias_instability_factor * x.bias_instability.value; });
  }
  if (x.rate_random_walk.found) {
    line(std::string("x: ") + s.rate_random_walk + " line",
         [&](double tau) { return x.rate_random_walk.value * std::sqrt(tau / 3.0); });
  }
  out.push_back({"allan-" + slug(record.step) + "-" + s.name,
                 std::string("Allan deviation of the ") + s.name + " axes of static record " +
                     record.step + " (log-log), with the lines of the x axis' noise terms",
                 svg(plot)});
}

void allan_figures(const CampaignReport& report, std::vector<Figure>& out) {
  for (const StaticRecordReport& r : report.static_records) {
    allan_figure(r, gyro_units, r.figures.gyro_adev, r.figures.gyro_terms, out);
    allan_figure(r, accel_units, r.figures.accel_adev, r.figures.accel_terms, out);
  }
}

}  // namespace

std::vector<Figure> report_figures(const CampaignReport& report) {
  std::vector<Figure> figures;
  heading_figures(report, figures);
  temperature_figure(report, figures);
  calibration_figures(report, figures);
  cold_start_figures(report, figures);
  allan_figures(report, figures);
  // Names that slug to the same id (two tables "T 1" and "T-1") get a number; one set of the ids
  // so far, as a results CSV may hold tens of thousands of tables.
  std::unordered_set<std::string> ids;
  for (std::size_t i = 0; i < figures.size(); ++i) {
    if (!ids.insert(figures[i].id).second) {
      figures[i].id += "-" + std::to_string(i + 1);
      ids.insert(figures[i].id);
    }
  }
  return figures;
}

std::string report_html(const CampaignReport& report, std::string_view markdown,
                        const std::vector<Figure>& figures) {
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<title>Campaign report: " + escape_xml(report.campaign.name) + "</title>\n";
  html += std::string("<style>") + style_sheet + "</style>\n</head>\n<body>\n";
  html += "<div class=\"wide\">\n" + markdown_html(markdown) + "</div>\n";
  html += "<h2>Figures</h2>\n";
  if (figures.empty()) html += "<p>None.</p>\n";
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const Figure& f = figures[i];
    html += "<figure id=\"" + f.id + "\">\n";
    html += inline_svg(f.svg);
    html += "\n<figcaption>Figure " + std::to_string(i + 1) + ". " + escape_xml(f.caption) +
            "</figcaption>\n</figure>\n";
  }
  html += "</body>\n</html>\n";
  return html;
}

}  // namespace reports
