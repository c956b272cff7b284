// The HTML report as a browser shows it: headless Chromium (Debian's `chromium`) renders a
// report with every kind of figure; the page's DOM must hold each figure with its SVG, the
// screenshot must not be blank, and every figure file must be well-formed XML.
#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "alignment/units.hpp"
#include "reports/figures.hpp"
#include "reports/report.hpp"
#include "tests/process.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using procedures::CompensationSet;
using procedures::Start;
using testing::HasSubstr;

// Counts the pixels of a PNG that differ from its first (the page's background), and the
// distinct colours: an 8-bit RGB or RGBA PNG, unfiltered as the PNG specification says.
constexpr const char* png_census = R"py(
import struct, sys, zlib
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n', 'not a PNG'
pos, idat = 8, b''
while pos < len(data):
    length, kind = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + length]
    if kind == b'IHDR':
        width, height, depth, colour = struct.unpack('>IIBB', body[:10])
    elif kind == b'IDAT':
        idat += body
    pos += 12 + length
assert depth == 8 and colour in (2, 6), 'unexpected PNG format'
bpp = 3 if colour == 2 else 4
raw, stride = zlib.decompress(idat), width * bpp
prev, rows, i = bytearray(stride), [], 0
for _ in range(height):
    f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
    i += 1 + stride
    for x in range(stride):
        a = line[x - bpp] if x >= bpp else 0
        b = prev[x]
        c = prev[x - bpp] if x >= bpp else 0
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + b) & 255
        elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
background = rows[0][:3]
other, colours = 0, set()
for row in rows:
    for x in range(0, stride, bpp):
        px = row[x:x + 3]
        colours.add(px)
        if px != background:
            other += 1
print(width * height, other, len(colours))
)py";

// A report with one of every figure: a table's heading errors, the monitor log through a
// temperature calibration and the cold starts of a series.
reports::CampaignReport sample_report() {
  reports::CampaignReport report;
  report.campaign.id = 3;
  report.campaign.name = "render <&> check";
  report.step_names = {"temperature-cal", "cold-0", "warm-0"};
  for (const Start start : {Start::cold, Start::warm}) {
    reports::SeriesReport s;
    s.name = start == Start::cold ? "cold-0" : "warm-0";
    s.table = "Table 1";
    s.start = start;
    s.compensation = CompensationSet::none;
    std::vector<double> errors;
    for (std::size_t i = 0; i < 6; ++i) {
      reports::TrialRow row;
      row.trial_index = i;
      row.error_deg = (start == Start::cold ? -0.34 : 0.0) + 0.02 * std::sin(1.0 + i);
      row.heading_deg = row.error_deg;
      errors.push_back(row.error_deg);
      s.trials.push_back(row);
    }
    s.statistics = reports::error_statistics(errors);
    report.series.push_back(s);
  }
  procedures::CoefficientSet set;
  set.kind = procedures::CoefficientKind::temperature;
  set.imu_serial = "SIM-1";
  set.source = "step temperature-cal";
  for (std::size_t axis = 0; axis < 3; ++axis) {
    procedures::AxisCoefficients a;
    a.axis = axis;
    a.cubic.k = {1e-3 * static_cast<double>(axis + 1), 2e-5, 0.0, 0.0};
    a.cubic.x_min = -40.0;
    a.cubic.x_max = 60.0;
    set.axes.push_back(a);
  }
  report.calibrations = {set};
  report.spreads = {std::nullopt};
  for (int minute = 0; minute < 600; ++minute) {
    procedures::MonitorRecord r;
    r.bench_time_s = 60.0 * minute;
    r.step_index = 0;
    r.chamber_air_c = 10.0 + 50.0 * std::sin(minute / 100.0);
    r.imu_temp_c = r.chamber_air_c + 2.0;
    r.samples = 12000;
    for (std::size_t axis = 0; axis < 3; ++axis) {
      r.accel_error_mps2[axis] = set.axes[axis].cubic(r.imu_temp_c) + 1e-5 * std::cos(minute);
    }
    report.monitor.push_back(r);
  }
  reports::ColdStartTrace trace;
  trace.series = "cold-0";
  trace.compensation = CompensationSet::temperature_slope;
  for (int t = 0; t < 300; ++t) {
    trace.time_s.push_back(t);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      trace.raw_mps2[axis].push_back(1e-6 * t * static_cast<double>(axis + 1));
      trace.compensated_mps2[axis].push_back(1e-8 * t);
    }
  }
  report.cold_starts = {trace};
  return report;
}

class HtmlReport : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("html-report-test-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Headless Chromium with a profile of its own (CI has no home to write to), as root too.
  test_process::RunResult chromium(const std::vector<std::string>& args) {
    std::vector<std::string> all = {
        CHROMIUM,        "--headless",        "--no-sandbox",
        "--disable-gpu", "--hide-scrollbars", "--user-data-dir=" + (dir_ / "profile").string()};
    all.insert(all.end(), args.begin(), args.end());
    all.push_back("file://" + (dir_ / "report.html").string());
    return test_process::run(all);
  }

  fs::path dir_;
};

TEST_F(HtmlReport, ChromiumRendersEveryFigure) {
  const reports::CampaignReport report = sample_report();
  reports::write_report(report, dir_);
  const std::vector<reports::Figure> figures = reports::report_figures(report);
  // Heading errors, temperatures, four calibration views and the cold starts' three axes.
  ASSERT_EQ(figures.size(), 9U);

  const auto dom = chromium({"--dump-dom"});
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_THAT(dom.out, HasSubstr("<title>Campaign report: render &lt;&amp;&gt; check</title>"));
  EXPECT_THAT(dom.out, HasSubstr("<table>"));
  for (const reports::Figure& figure : figures) {
    const auto at = dom.out.find("<figure id=\"" + figure.id + "\">");
    ASSERT_NE(at, std::string::npos) << figure.id << " is not on the page";
    // Chromium parsed the figure's SVG as SVG: it is in the DOM, with its namespace.
    EXPECT_EQ(dom.out.find("<svg xmlns=\"http://www.w3.org/2000/svg\"", at),
              dom.out.find("<svg", at))
        << figure.id;
    EXPECT_LT(dom.out.find("<svg", at), dom.out.find("</figure>", at)) << figure.id;
  }

  const fs::path png = dir_ / "page.png";
  const auto shot = chromium({"--window-size=1100,4000", "--screenshot=" + png.string()});
  ASSERT_EQ(shot.exit_code, 0) << shot.err;
  const auto census = test_process::run({PYTHON3, "-c", png_census, png.string()});
  ASSERT_EQ(census.exit_code, 0) << census.err;
  std::istringstream numbers(census.out);
  double pixels = 0;
  double drawn = 0;
  double colours = 0;
  numbers >> pixels >> drawn >> colours;
  ASSERT_EQ(pixels, 1100.0 * 4000.0);
  // Text, tables and nine 880 x 400 charts: far more than 1 % of the page is drawn, in the
  // palette's colours and the text's anti-aliased greys (a blank page has one colour).
  EXPECT_GT(drawn / pixels, 0.01);
  EXPECT_GT(colours, 50.0);
}

TEST_F(HtmlReport, EveryFigureFileIsWellFormedSvg) {
  const auto written = reports::write_report(sample_report(), dir_);
  std::size_t svgs = 0;
  for (const fs::path& file : written) {
    if (file.extension() != ".svg") continue;
    ++svgs;
    EXPECT_EQ(file.parent_path(), dir_ / "figures");
    const auto parsed =
        test_process::run({PYTHON3, "-c",
                           "import sys, xml.etree.ElementTree as E\n"
                           "root = E.parse(sys.argv[1]).getroot()\n"
                           "assert root.tag == '{http://www.w3.org/2000/svg}svg', root.tag\n",
                           file.string()});
    EXPECT_EQ(parsed.exit_code, 0) << file << ": " << parsed.err;
  }
  EXPECT_EQ(svgs, 9U);
}

TEST_F(HtmlReport, RawHtmlInStoredTextIsShownNotRun) {
  reports::CampaignReport report = sample_report();
  report.events.push_back({1, "2026-12-14T00:00:00Z", 1.0, "fault", "<script>alert(1)</script>"});
  reports::write_report(report, dir_, reports::ReportFiles{false, true, false, false});
  const std::string html = test_text::read_text(dir_ / "report.html");
  EXPECT_EQ(html.find("<script>"), std::string::npos);
  EXPECT_THAT(html, HasSubstr("&lt;script&gt;alert(1)&lt;/script&gt;"));
}

}  // namespace
