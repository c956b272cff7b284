#include "reports/svg_plot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "tests/process.hpp"

namespace {

namespace fs = std::filesystem;
using reports::Plot;
using reports::PlotSeries;
using testing::HasSubstr;
using testing::Not;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// A chart of two series, one with a gap.
Plot sample_plot() {
  Plot plot;
  plot.title = "Warm-up drift";
  plot.x_label = "Time (s)";
  plot.y_label = "Bias (mg)";
  plot.series.push_back(
      {"raw", {0.3, 2.0, 5.0, 9.7}, {1.0, 4.0, 2.0, 3.0}, PlotSeries::Style::line});
  plot.series.push_back(
      {"compensated", {0.3, 2.0, 5.0, 9.7}, {0.5, nan, 0.7, 0.6}, PlotSeries::Style::markers});
  return plot;
}

// Whether Python's XML parser accepts `svg` (exit status 0), through a scratch file.
bool parses_as_xml(const std::string& svg) {
  const fs::path file = fs::temp_directory_path() /
                        ("svg-plot-test-" + std::to_string(::getpid()) + "-" +
                         testing::UnitTest::GetInstance()->current_test_info()->name() + ".svg");
  std::ofstream(file, std::ios::binary) << svg;
  const auto result = test_process::run(
      {"/usr/bin/python3", "-c", "import sys,xml.etree.ElementTree as E; E.parse(sys.argv[1])",
       file.string()});
  fs::remove(file);
  if (result.exit_code != 0) ADD_FAILURE() << result.err;
  return result.exit_code == 0;
}

// The contents of every `<text>` inside the group of class `cls` ("x-ticks", "legend").
std::vector<std::string> texts_in_group(const std::string& svg, const std::string& cls) {
  const std::size_t begin = svg.find("<g class=\"" + cls + "\"");
  if (begin == std::string::npos) return {};
  const std::string group = svg.substr(begin, svg.find("</g>", begin) - begin);
  std::vector<std::string> texts;
  const std::regex text(R"(<text[^>]*>([^<]*)</text>)");
  for (std::sregex_iterator it(group.begin(), group.end(), text), end; it != end; ++it) {
    texts.push_back((*it)[1]);
  }
  return texts;
}

// Every value of attribute `name` in `svg`. (No std::regex over the whole document: libstdc++'s
// recursive matcher overflows the stack on a path of thousands of points.)
std::vector<std::string> attributes(const std::string& svg, const std::string& name) {
  std::vector<std::string> values;
  const std::string key = " " + name + "=\"";
  for (std::size_t at = svg.find(key); at != std::string::npos; at = svg.find(key, at)) {
    at += key.size();
    values.push_back(svg.substr(at, svg.find('"', at) - at));
  }
  return values;
}

// The d attribute of the first path of class `cls` ("series-line", "series-markers").
std::string path_data(const std::string& svg, const std::string& cls) {
  const std::string key = "<path class=\"" + cls + "\" d=\"";
  const std::size_t at = svg.find(key);
  if (at == std::string::npos) return {};
  const std::size_t begin = at + key.size();
  return svg.substr(begin, svg.find('"', begin) - begin);
}

std::size_t count_of(const std::string& text, char c) {
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), c));
}

// Checks that the labels are nice ticks covering [lo, hi]: 4-8 of them, a step of 1, 2 or 5 x
// 10^k, evenly spaced, the first at or below lo and the last at or above hi.
void expect_nice_ticks(const std::vector<std::string>& labels, double lo, double hi) {
  ASSERT_GE(labels.size(), 4u);
  ASSERT_LE(labels.size(), 8u);
  std::vector<double> ticks;
  for (const auto& label : labels) {
    ticks.push_back(std::stod(label));
  }
  const double step = ticks[1] - ticks[0];
  ASSERT_GT(step, 0.0);
  const double decade = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
  const double mantissa = step / decade;
  // The labels are rounded to the step's decimals: the mantissa to a part in 10^6 at worst.
  EXPECT_TRUE(std::abs(mantissa - 1.0) < 1e-6 || std::abs(mantissa - 2.0) < 1e-6 ||
              std::abs(mantissa - 5.0) < 1e-6)
      << "step " << step;
  for (std::size_t i = 1; i < ticks.size(); ++i) {
    EXPECT_NEAR(ticks[i] - ticks[i - 1], step, step * 1e-6) << labels[i];
  }
  EXPECT_LE(ticks.front(), lo);
  EXPECT_GE(ticks.back(), hi);
}

TEST(SvgPlot, NormalPlotParsesAsXml) {
  EXPECT_TRUE(parses_as_xml(reports::svg(sample_plot())));
}

TEST(SvgPlot, RootIsSvgWithNamespaceSizeAndViewBox) {
  const std::string svg = reports::svg(sample_plot());
  ASSERT_EQ(svg.rfind("<svg ", 0), 0u);
  const std::string root = svg.substr(0, svg.find('>'));
  EXPECT_THAT(root, HasSubstr("xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_THAT(root, HasSubstr("width=\"880\""));
  EXPECT_THAT(root, HasSubstr("height=\"400\""));
  EXPECT_THAT(root, HasSubstr("viewBox=\"0 0 880 400\""));
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
}

TEST(SvgPlot, ShowsTitleAxisLabelsAndEveryLegendLabel) {
  const std::string svg = reports::svg(sample_plot());
  EXPECT_THAT(svg, HasSubstr(">Warm-up drift</text>"));
  EXPECT_THAT(svg, HasSubstr(">Time (s)</text>"));
  EXPECT_THAT(svg, HasSubstr(">Bias (mg)</text>"));
  EXPECT_EQ(texts_in_group(svg, "legend"), (std::vector<std::string>{"raw", "compensated"}));
}

TEST(SvgPlot, EscapesMarkupAndKeepsNonAscii) {
  Plot plot = sample_plot();
  plot.title = "Bias <&> \"drift\" 'raw'";
  plot.x_label = "Temperature (°C)";
  plot.y_label = "Bias (µg), 1σ";
  plot.series[0].label = "a<b & c>d";
  plot.series[1].label = "it's \"σ\"";
  const std::string svg = reports::svg(plot);
  EXPECT_TRUE(parses_as_xml(svg));
  EXPECT_THAT(svg, HasSubstr(">Bias &lt;&amp;&gt; &quot;drift&quot; &apos;raw&apos;</text>"));
  EXPECT_THAT(svg, HasSubstr(">Temperature (°C)</text>"));
  EXPECT_THAT(svg, HasSubstr(">Bias (µg), 1σ</text>"));
  EXPECT_EQ(texts_in_group(svg, "legend"),
            (std::vector<std::string>{"a&lt;b &amp; c&gt;d", "it&apos;s &quot;σ&quot;"}));
  EXPECT_THAT(svg, Not(HasSubstr("<&>")));
}

TEST(SvgPlot, DropsControlCharactersXmlCannotHold) {
  Plot plot = sample_plot();
  plot.title = std::string("bell\x07 and escape\x1b");
  const std::string svg = reports::svg(plot);
  EXPECT_TRUE(parses_as_xml(svg));
  EXPECT_THAT(svg, HasSubstr(">bell and escape</text>"));
}

TEST(SvgPlot, TicksAreNiceAndCoverTheData) {
  const std::string svg = reports::svg(sample_plot());
  // 0.3..9.7 over at most 7 intervals: a step of 2, from 0 to 10.
  EXPECT_EQ(texts_in_group(svg, "x-ticks"),
            (std::vector<std::string>{"0", "2", "4", "6", "8", "10"}));
  expect_nice_ticks(texts_in_group(svg, "y-ticks"), 0.5, 4.0);
}

TEST(SvgPlot, TickLabelsHaveTheStepsDecimals) {
  Plot plot;
  plot.series.push_back({"s", {0.05, 0.9}, {-0.0042, 0.0131}, PlotSeries::Style::line});
  const std::string svg = reports::svg(plot);
  EXPECT_EQ(texts_in_group(svg, "x-ticks"),
            (std::vector<std::string>{"0.0", "0.2", "0.4", "0.6", "0.8", "1.0"}));
  EXPECT_EQ(texts_in_group(svg, "y-ticks"),
            (std::vector<std::string>{"-0.005", "0.000", "0.005", "0.010", "0.015"}));
}

TEST(SvgPlot, TicksStayNiceAndShortAtAnyMagnitude) {
  const std::vector<std::pair<double, double>> ranges = {{1e-7, 3.2e-6},  {2.5e6, 9.1e7},
                                                         {-345.6, -12.1}, {1000.0, 1000.03},
                                                         {-1e-12, 1e-12}, {0.0, 1e300}};
  for (const auto& [lo, hi] : ranges) {
    SCOPED_TRACE(std::to_string(lo) + " .. " + std::to_string(hi));
    Plot plot;
    plot.series.push_back({"s", {lo, hi}, {lo, hi}, PlotSeries::Style::line_and_markers});
    const std::string svg = reports::svg(plot);
    const auto labels = texts_in_group(svg, "y-ticks");
    expect_nice_ticks(labels, lo, hi);
    for (const auto& label : labels) {
      EXPECT_LE(label.size(), 9u) << label;
    }
  }
}

TEST(SvgPlot, SmallAndLargeMagnitudesSwitchToExponentLabels) {
  Plot plot;
  plot.series.push_back({"s", {1e-7, 3.2e-6}, {2.5e6, 9.1e7}, PlotSeries::Style::line});
  const std::string svg = reports::svg(plot);
  EXPECT_EQ(texts_in_group(svg, "x-ticks"),
            (std::vector<std::string>{"0", "5e-07", "1.0e-06", "1.5e-06", "2.0e-06", "2.5e-06",
                                      "3.0e-06", "3.5e-06"}));
  EXPECT_EQ(texts_in_group(svg, "y-ticks"),
            (std::vector<std::string>{"0", "2e+07", "4e+07", "6e+07", "8e+07", "1.0e+08"}));
}

TEST(SvgPlot, NanSplitsALineIntoTwoSubpathsAndIsNoMarker) {
  Plot plot;
  plot.series.push_back(
      {"s", {0, 1, 2, 3, 4, 5}, {1, 2, nan, 3, 4, 5}, PlotSeries::Style::line_and_markers});
  plot.series.push_back({"t", {0, 1, nan, 3}, {2, 2, 2, 2}, PlotSeries::Style::line});
  const std::string svg = reports::svg(plot);
  const std::string line = path_data(svg, "series-line");
  EXPECT_EQ(count_of(line, 'M'), 2u) << line;
  EXPECT_EQ(count_of(line, 'L'), 3u) << line;
  // One marker per finite point, each a closed shape.
  EXPECT_EQ(count_of(path_data(svg, "series-markers"), 'Z'), 5u);
  EXPECT_TRUE(parses_as_xml(svg));
  for (const char* word : {"nan", "NaN", "NAN", "inf", "Inf", "INF"}) {
    EXPECT_THAT(svg, Not(HasSubstr(word)));
  }
}

TEST(SvgPlot, InfinitiesAreGapsAndNeverPrint) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  Plot plot;
  plot.series.push_back({"s", {0, 1, 2, 3}, {1, inf, -inf, 2}, PlotSeries::Style::line});
  const std::string svg = reports::svg(plot);
  EXPECT_EQ(count_of(path_data(svg, "series-line"), 'M'), 2u);
  expect_nice_ticks(texts_in_group(svg, "y-ticks"), 1.0, 2.0);
  EXPECT_THAT(svg, Not(HasSubstr("inf")));
}

TEST(SvgPlot, NoDataShowsFrameTitleLabelsAndNoDataText) {
  Plot empty = sample_plot();
  empty.series.clear();
  Plot all_nan = sample_plot();
  for (auto& series : all_nan.series) {
    series.y.assign(series.x.size(), nan);
  }
  for (const Plot& plot : {empty, all_nan}) {
    const std::string svg = reports::svg(plot);
    EXPECT_TRUE(parses_as_xml(svg));
    EXPECT_THAT(svg, HasSubstr("class=\"frame\""));
    EXPECT_THAT(svg, HasSubstr(">Warm-up drift</text>"));
    EXPECT_THAT(svg, HasSubstr(">Time (s)</text>"));
    EXPECT_THAT(svg, HasSubstr(">Bias (mg)</text>"));
    EXPECT_THAT(svg, HasSubstr(">no data</text>"));
    EXPECT_THAT(svg, Not(HasSubstr("series-line")));
    EXPECT_TRUE(texts_in_group(svg, "x-ticks").empty());
    EXPECT_THAT(svg, Not(HasSubstr("nan")));
  }
}

TEST(SvgPlot, SinglePointIsADotInAPaddedRange) {
  Plot plot;
  plot.series.push_back({"one", {3.0}, {5.0}, PlotSeries::Style::line});
  const std::string svg = reports::svg(plot);
  EXPECT_TRUE(parses_as_xml(svg));
  // 5 +- 10%: 4.5..5.5.
  expect_nice_ticks(texts_in_group(svg, "y-ticks"), 4.5, 5.5);
  expect_nice_ticks(texts_in_group(svg, "x-ticks"), 2.7, 3.3);
  // A lone point's line is a zero-length segment, drawn as its round cap.
  EXPECT_THAT(path_data(svg, "series-line"), testing::MatchesRegex("M[0-9.]+ [0-9.]+h0"));
  EXPECT_THAT(svg, Not(HasSubstr("nan")));
}

TEST(SvgPlot, ConstantSeriesGetsARangePaddedAroundTheValue) {
  Plot plot;
  plot.series.push_back({"zero", {0, 1, 2, 3}, {0, 0, 0, 0}, PlotSeries::Style::line});
  std::string svg = reports::svg(plot);
  EXPECT_TRUE(parses_as_xml(svg));
  // Around 0 the range is +-1.
  expect_nice_ticks(texts_in_group(svg, "y-ticks"), -1.0, 1.0);

  plot.series[0].y.assign(4, -2e-9);
  svg = reports::svg(plot);
  EXPECT_TRUE(parses_as_xml(svg));
  expect_nice_ticks(texts_in_group(svg, "y-ticks"), -2.2e-9, -1.8e-9);
}

TEST(SvgPlot, MismatchedLengthsThrowNamingTheSeries) {
  Plot plot = sample_plot();
  plot.series[1].y.pop_back();
  try {
    reports::svg(plot);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"compensated\""));
    EXPECT_THAT(e.what(), HasSubstr("4 x values but 3 y values"));
  }
}

TEST(SvgPlot, SeriesPastThePaletteGetADashPatternToo) {
  Plot plot;
  for (int i = 0; i < 10; ++i) {
    plot.series.push_back({"s" + std::to_string(i), {0, 1}, {0.0 + i, 1.0 + i}});
  }
  const std::string svg = reports::svg(plot);
  std::set<std::string> styles;
  std::set<std::string> colours;
  const std::regex line(R"rx(class="series-line" d="[^"]*" stroke="([^"]*)"([^/]*)/>)rx");
  for (std::sregex_iterator it(svg.begin(), svg.end(), line), end; it != end; ++it) {
    colours.insert((*it)[1]);
    std::smatch dash;
    const std::string rest = (*it)[2];
    const bool dashed = std::regex_search(rest, dash, std::regex("stroke-dasharray=\"([^\"]*)\""));
    styles.insert(std::string((*it)[1]) + " " + (dashed ? std::string(dash[1]) : "solid"));
  }
  EXPECT_EQ(colours.size(), 7u);
  EXPECT_EQ(styles.size(), 10u);
  EXPECT_EQ(texts_in_group(svg, "legend").size(), 10u);
}

TEST(SvgPlot, StrokesAndTextAreReadableInPrint) {
  const std::string svg = reports::svg(sample_plot());
  const auto widths = attributes(svg, "stroke-width");
  ASSERT_FALSE(widths.empty());
  for (const auto& w : widths) {
    EXPECT_GE(std::stod(w), 1.5) << w;
  }
  const auto sizes = attributes(svg, "font-size");
  ASSERT_FALSE(sizes.empty());
  for (const auto& s : sizes) {
    EXPECT_GE(std::stod(s), 11.0) << s;
  }
  // Text is black: no fill on any text or text group.
  EXPECT_FALSE(std::regex_search(svg, std::regex("<(text|g)[^>]* fill=")));
}

TEST(SvgPlot, ManyPointsAreOnePathWithShortCoordinates) {
  Plot plot;
  PlotSeries series{"dense", {}, {}, PlotSeries::Style::line_and_markers};
  for (int i = 0; i < 20000; ++i) {
    series.x.push_back(i * 1e-3);
    series.y.push_back(std::sin(i * 1e-3) / 3.0);
  }
  plot.series.push_back(series);
  const std::string svg = reports::svg(plot);
  // Background, grid, tick marks, line, markers, frame, legend sample and marker.
  EXPECT_LE(std::count(svg.begin(), svg.end(), '<'), 100);
  for (const auto& d : attributes(svg, "d")) {
    // No three digits right after a decimal point: at most 2 decimals.
    const auto digit = [&](std::size_t i) {
      return std::isdigit(static_cast<unsigned char>(d[i]));
    };
    for (std::size_t i = 3; i < d.size(); ++i) {
      ASSERT_FALSE(d[i - 3] == '.' && digit(i - 2) && digit(i - 1) && digit(i))
          << d.substr(i - 3, 8);
    }
  }
  // 20000 points over 472 px with 2 decimals: points that print alike are drawn once.
  EXPECT_LT(count_of(path_data(svg, "series-line"), 'L'), 20000u);
  EXPECT_TRUE(parses_as_xml(svg));
}

}  // namespace
