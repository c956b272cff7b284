#include "reports/svg_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <utility>

#include "devices/text.hpp"

namespace reports {
namespace {

// ---------------------------------------------------------------------------------------------
// Layout [px]: the plot area, with the tick labels and axis labels left of and below it, the
// title above it and the legend right of it.

constexpr double width = 880.0;  // the legend gets 300 px: labels of about 40 characters
constexpr double height = 400.0;
constexpr double area_left = 78.0;
constexpr double area_right = 550.0;
constexpr double area_top = 40.0;
constexpr double area_bottom = 340.0;
constexpr double tick_length = 5.0;
constexpr double legend_row = 20.0;
constexpr double legend_sample = 24.0;  // the width of a legend entry's line sample

// Okabe-Ito, colour-blind safe (Okabe & Ito 2008), in an order that keeps neighbours apart;
// its yellow is left out, too pale on white paper.
constexpr std::array<std::string_view, 7> palette = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                                     "#E69F00", "#56B4E9", "#000000"};
// Past the palette, each round of colours gets the next dash pattern ("" is solid).
constexpr std::array<std::string_view, 4> dashes = {"", "7 4", "2 3", "9 3 2 3"};

// A marker: where its path starts relative to the point, and the rest of it (relative moves).
struct MarkerShape {
  double dx;
  double dy;
  std::string_view tail;
};
// Circle, square, triangle and diamond, about 7 px across.
constexpr std::array<MarkerShape, 4> markers = {{
    {-3.5, 0.0, "a3.5 3.5 0 1 0 7 0a3.5 3.5 0 1 0 -7 0Z"},
    {-3.2, -3.2, "h6.4v6.4h-6.4Z"},
    {0.0, -4.2, "l4 7h-8Z"},
    {0.0, -4.5, "l4.5 4.5l-4.5 4.5l-4.5 -4.5Z"},
}};

// A value that can be drawn: finite, and small enough that a range of two of them is finite.
bool plottable(double v) {
  return std::abs(v) <= 1e300;
}

// ---------------------------------------------------------------------------------------------
// Text.

}  // namespace

std::string escape_xml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  // Bytes that are not UTF-8 (text stored before it was checked) show as U+FFFD: an XML parser
  // refuses the whole figure for one of them.
  for (const char c : devices::valid_utf8(text)) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // XML 1.0 allows no C0 control character but tab, newline and carriage return.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n' || c == '\r') {
          out += c;
        }
    }
  }
  return out;
}

namespace {

// A coordinate [px] with at most 2 decimals, trailing zeros dropped, never "-0".
std::string num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", v);
  std::string s = buffer;
  while (s.back() == '0')
    s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

// ---------------------------------------------------------------------------------------------
// Axes.

// An axis from tick `first` * step to tick `last` * step.
struct Axis {
  double step = 1.0;
  int step_exponent = 0;  // step = (1, 2 or 5) x 10^step_exponent
  double first = 0.0;     // integer tick indices, kept in double: they can pass 2^31
  double last = 1.0;
  bool scientific = false;  // labels in "%e" style

  double lo() const { return first * step; }
  double hi() const { return last * step; }
  double tick(double index) const { return index == 0.0 ? 0.0 : index * step; }  // never -0
};

// The axis with the smallest 1/2/5 x 10^k step that covers [lo, hi] in at most 7 intervals.
// The step before it needs 8 or more, so this one needs at least 3: 4-8 ticks.
Axis nice_axis(double lo, double hi) {
  if (lo == hi) {
    const double pad = lo == 0.0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  // A step of a tenth of the range's decade needs 10 or more intervals: the search starts there.
  Axis axis;
  for (int k = static_cast<int>(std::floor(std::log10(hi - lo))) - 1;; ++k) {
    for (const double mantissa : {1.0, 2.0, 5.0}) {
      axis.step = mantissa * std::pow(10.0, k);
      axis.step_exponent = k;
      // The slack keeps a bound that is a tick up to rounding (0.6 / 0.2) from adding an interval.
      axis.first = std::floor(lo / axis.step + 1e-9);
      axis.last = std::ceil(hi / axis.step - 1e-9);
      if (axis.last - axis.first <= 7.0) {
        const double largest = std::max(std::abs(axis.lo()), std::abs(axis.hi()));
        axis.scientific = largest >= 1e6 || k < -4;
        return axis;
      }
    }
  }
}

// A tick's label, to the step's decimals: "0.25" for a step of 0.05, "1.5e+07" for 5e+06.
std::string tick_label(const Axis& axis, double index) {
  const double value = axis.tick(index);
  char buffer[32];
  if (!axis.scientific) {
    std::snprintf(buffer, sizeof buffer, "%.*f", std::max(0, -axis.step_exponent), value);
    return buffer;
  }
  if (value == 0.0) return "0";
  // The mantissa's decimals reach down to the step's decade.
  const int exponent = static_cast<int>(std::floor(std::log10(std::abs(value)) + 1e-9));
  std::snprintf(buffer, sizeof buffer, "%.*e", std::max(0, exponent - axis.step_exponent), value);
  return buffer;
}

double to_px_x(const Axis& axis, double v) {
  return area_left + (v - axis.lo()) / (axis.hi() - axis.lo()) * (area_right - area_left);
}
double to_px_y(const Axis& axis, double v) {
  return area_bottom - (v - axis.lo()) / (axis.hi() - axis.lo()) * (area_bottom - area_top);
}

// ---------------------------------------------------------------------------------------------
// Series.

bool has_line(PlotSeries::Style style) {
  return style != PlotSeries::Style::markers;
}
bool has_markers(PlotSeries::Style style) {
  return style != PlotSeries::Style::line;
}

// The stroke attributes of series `index`'s line: its colour, and its dash pattern past the
// palette.
std::string stroke(std::size_t index) {
  std::string out = "stroke=\"" + std::string(palette[index % palette.size()]) +
                    "\" stroke-width=\"2\" fill=\"none\"";
  const std::string_view dash = dashes[(index / palette.size()) % dashes.size()];
  if (!dash.empty()) out += " stroke-dasharray=\"" + std::string(dash) + "\"";
  return out;
}

// The marker of series `index` at (x, y) [px], as path data.
std::string marker_at(std::size_t index, double x, double y) {
  const MarkerShape& shape = markers[index % markers.size()];
  return "M" + num(x + shape.dx) + " " + num(y + shape.dy) + std::string(shape.tail);
}

// One series: its line as one path (a subpath per run between gaps) and its markers as another.
// A point that prints like the one before it is left out: it would draw nothing new.
void write_series(std::string& out, const PlotSeries& series, std::size_t index, const Axis& x_axis,
                  const Axis& y_axis) {
  std::string line;
  std::string marks;
  std::string previous;        // the last point drawn, as printed, in the current run
  std::size_t run_points = 0;  // points drawn in the current run
  const auto end_run = [&] {
    // A lone point is a dot: a zero-length segment shows as the round cap.
    if (run_points == 1) line += "h0";
    run_points = 0;
    previous.clear();
  };
  for (std::size_t i = 0; i < series.x.size(); ++i) {
    if (!plottable(series.x[i]) || !plottable(series.y[i])) {
      end_run();
      continue;
    }
    const double px = to_px_x(x_axis, series.x[i]);
    const double py = to_px_y(y_axis, series.y[i]);
    std::string point = num(px) + " " + num(py);
    if (point == previous) continue;
    line += (run_points == 0 ? "M" : "L") + point;
    ++run_points;
    marks += marker_at(index, px, py);
    previous = std::move(point);
  }
  end_run();

  const std::string colour(palette[index % palette.size()]);
  out += "<g class=\"series\">\n";
  if (has_line(series.style) && !line.empty()) {
    out += "<path class=\"series-line\" d=\"" + line + "\" " + stroke(index) +
           " stroke-linejoin=\"round\" stroke-linecap=\"round\"/>\n";
  }
  if (has_markers(series.style) && !marks.empty()) {
    out += "<path class=\"series-markers\" d=\"" + marks + "\" fill=\"" + colour + "\"/>\n";
  }
  out += "</g>\n";
}

// The legend right of the plot area: per series a line sample and/or its marker, and its label.
void write_legend(std::string& out, const std::vector<PlotSeries>& series) {
  out += "<g class=\"legend\" font-size=\"12\">\n";
  const double x = area_right + 16.0;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const double y = area_top + 8.0 + legend_row * static_cast<double>(i);
    if (has_line(series[i].style)) {
      out += "<path d=\"M" + num(x) + " " + num(y) + "h" + num(legend_sample) + "\" " + stroke(i) +
             "/>\n";
    }
    if (has_markers(series[i].style)) {
      out += "<path d=\"" + marker_at(i, x + legend_sample / 2.0, y) + "\" fill=\"" +
             std::string(palette[i % palette.size()]) + "\"/>\n";
    }
    out += "<text x=\"" + num(x + legend_sample + 8.0) + "\" y=\"" + num(y + 4.0) + "\">" +
           escape_xml(series[i].label) + "</text>\n";
  }
  out += "</g>\n";
}

// Grid lines, tick marks and tick labels of both axes.
void write_ticks(std::string& out, const Axis& x_axis, const Axis& y_axis) {
  std::string grid;
  std::string marks;
  std::string x_labels;
  std::string y_labels;
  for (double i = x_axis.first; i <= x_axis.last; ++i) {
    const std::string x = num(to_px_x(x_axis, x_axis.tick(i)));
    grid += "M" + x + " " + num(area_top) + "V" + num(area_bottom);
    marks += "M" + x + " " + num(area_bottom) + "v" + num(tick_length);
    x_labels += "<text x=\"" + x + "\" y=\"" + num(area_bottom + tick_length + 14.0) + "\">" +
                tick_label(x_axis, i) + "</text>\n";
  }
  for (double i = y_axis.first; i <= y_axis.last; ++i) {
    const double py = to_px_y(y_axis, y_axis.tick(i));
    const std::string y = num(py);
    grid += "M" + num(area_left) + " " + y + "H" + num(area_right);
    marks += "M" + num(area_left) + " " + y + "h" + num(-tick_length);
    // The baseline a third of the font size below the tick centres the digits on it.
    y_labels += "<text x=\"" + num(area_left - tick_length - 4.0) + "\" y=\"" + num(py + 4.0) +
                "\">" + tick_label(y_axis, i) + "</text>\n";
  }
  out += "<path class=\"grid\" d=\"" + grid + "\" stroke=\"#d9d9d9\" stroke-width=\"1.5\"/>\n";
  out += "<path class=\"tick-marks\" d=\"" + marks + "\" stroke=\"#000\" stroke-width=\"1.5\"/>\n";
  out += "<g class=\"x-ticks\" font-size=\"12\" text-anchor=\"middle\">\n" + x_labels + "</g>\n";
  out += "<g class=\"y-ticks\" font-size=\"12\" text-anchor=\"end\">\n" + y_labels + "</g>\n";
}

}  // namespace

std::string svg(const Plot& plot) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  double x_lo = inf;
  double x_hi = -inf;
  double y_lo = inf;
  double y_hi = -inf;
  for (const auto& series : plot.series) {
    if (series.x.size() != series.y.size()) {
      throw std::invalid_argument("svg plot: series \"" + series.label + "\" has " +
                                  std::to_string(series.x.size()) + " x values but " +
                                  std::to_string(series.y.size()) + " y values");
    }
    for (std::size_t i = 0; i < series.x.size(); ++i) {
      if (!plottable(series.x[i]) || !plottable(series.y[i])) continue;
      x_lo = std::min(x_lo, series.x[i]);
      x_hi = std::max(x_hi, series.x[i]);
      y_lo = std::min(y_lo, series.y[i]);
      y_hi = std::max(y_hi, series.y[i]);
    }
  }
  const bool has_data = x_lo <= x_hi;

  const std::string w = num(width);
  const std::string h = num(height);
  std::string out = "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" + w +
                    "\" height=\"" + h + "\" viewBox=\"0 0 " + w + " " + h +
                    "\" font-family=\"sans-serif\">\n";
  out += "<rect width=\"" + w + "\" height=\"" + h + "\" fill=\"#fff\"/>\n";
  const double centre_x = (area_left + area_right) / 2.0;
  const double centre_y = (area_top + area_bottom) / 2.0;
  if (has_data) {
    const Axis x_axis = nice_axis(x_lo, x_hi);
    const Axis y_axis = nice_axis(y_lo, y_hi);
    write_ticks(out, x_axis, y_axis);
    for (std::size_t i = 0; i < plot.series.size(); ++i) {
      write_series(out, plot.series[i], i, x_axis, y_axis);
    }
    write_legend(out, plot.series);
  } else {
    out += "<text class=\"no-data\" x=\"" + num(centre_x) + "\" y=\"" + num(centre_y) +
           "\" font-size=\"14\" text-anchor=\"middle\">no data</text>\n";
  }
  out += "<rect class=\"frame\" x=\"" + num(area_left) + "\" y=\"" + num(area_top) + "\" width=\"" +
         num(area_right - area_left) + "\" height=\"" + num(area_bottom - area_top) +
         "\" fill=\"none\" stroke=\"#000\" stroke-width=\"1.5\"/>\n";
  out += "<text class=\"title\" x=\"" + num(centre_x) + "\" y=\"24\" font-size=\"16\"" +
         " font-weight=\"bold\" text-anchor=\"middle\">" + escape_xml(plot.title) + "</text>\n";
  out += "<text class=\"x-label\" x=\"" + num(centre_x) + "\" y=\"" + num(height - 14.0) +
         "\" font-size=\"13\" text-anchor=\"middle\">" + escape_xml(plot.x_label) + "</text>\n";
  // Rotated a quarter turn counter-clockwise about the origin: x is then minus the height.
  out += "<text class=\"y-label\" transform=\"rotate(-90)\" x=\"" + num(-centre_y) +
         "\" y=\"20\" font-size=\"13\" text-anchor=\"middle\">" + escape_xml(plot.y_label) +
         "</text>\n";
  out += "</svg>\n";
  return out;
}

}  // namespace reports
