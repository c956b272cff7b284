#pragma once

#include <string>
#include <string_view>
#include <vector>

/// Charts for the campaign reports, as standalone SVG documents.
namespace reports {

/// One data series of a chart: points (x[i], y[i]); a NaN in either breaks a line (a gap) and is
/// not drawn as a marker. So is an infinity, or any value beyond +-1e300 (the axis range must
/// stay finite).
struct PlotSeries {
  std::string label;  ///< legend text
  std::vector<double> x;
  std::vector<double> y;
  /// How the points are drawn: joined by a line, as markers, or both.
  enum class Style { line, markers, line_and_markers } style = Style::line;
};

/// A 2-D chart: title, axis labels (with units, e.g. "Temperature (°C)"), series.
struct Plot {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<PlotSeries> series;
};

/// `text` escaped for XML (and HTML) content and attribute values: &, <, >, " and ' as
/// entities; the C0 control characters XML 1.0 cannot hold (all but tab, newline and carriage
/// return) dropped; bytes that are not UTF-8 replaced by U+FFFD.
std::string escape_xml(std::string_view text);

/// A standalone, well-formed SVG 1.1 document (with xmlns, width/height and a viewBox, so it
/// scales when embedded inline in HTML) of `plot`, 880 x 400 px: a frame, "nice" ticks
/// (1/2/5 x 10^k steps, 4-8 per axis, the axis ending on ticks) with tick labels formatted to the
/// step's decimals, grid lines, axis labels, the title, a legend on the right (one entry per
/// series, its colour, dash pattern and marker), each series in a distinct colour of the
/// Okabe-Ito palette (yellow left out: it does not print on white) and, past the palette's seven
/// colours, a distinct dash pattern too. Text is XML-escaped (&, <, >, ", '); other control
/// characters, which XML 1.0 cannot hold, are dropped. Readable when printed: black text,
/// font-size >= 12 px, every stroke >= 1.5 px.
///
/// A series' line is one `<path>` (one subpath per run of points between gaps; a run of one
/// point is a dot) and its markers another; coordinates have at most 2 decimals.
/// Edge cases: no series or no finite point -> the frame, title, labels and a centred "no data"
/// text (no ticks, no legend); all points with the same x or y -> that axis spans the value
/// +-10% (+-1 around 0); an axis reaching 1e6 in magnitude, or with a step below 1e-4 -> tick
/// labels in "%e" style, to the step's decade ("0", "5e-07", "1.0e-06"; "1.5e+07").
/// \throws std::invalid_argument when a series' x and y have different lengths (the message
/// names the series).
std::string svg(const Plot& plot);

}  // namespace reports
