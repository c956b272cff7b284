#include "reports/results_csv.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "devices/input_error.hpp"
#include "tests/text.hpp"

namespace {

using test_text::read_text;
using test_text::three_decimals;

namespace fs = std::filesystem;
using procedures::CompensationSet;
using procedures::Outcome;
using procedures::Start;
using testing::HasSubstr;

const fs::path data_dir = fs::path(BENCH_SOURCE_DIR) / "tests" / "reports" / "data";

// ---------------------------------------------------------------------------------------------
// The paper's Tables 2 and 3 (tests/reports/data, the headings as the paper prints them).

TEST(ResultsCsv, PaperTable2GivesThePrintedPrecision) {
  const auto report = reports::read_results_csv(data_dir / "paper-table2.csv");
  ASSERT_EQ(report.series.size(), 2U);
  const auto& cold = report.series[0];
  const auto& warm = report.series[1];
  EXPECT_EQ(cold.name, "cold-90");
  EXPECT_EQ(cold.table, "Table 2");
  EXPECT_EQ(cold.start, Start::cold);
  EXPECT_EQ(cold.compensation, CompensationSet::temperature_slope);
  EXPECT_EQ(warm.name, "warm-90");
  EXPECT_EQ(warm.start, Start::warm);
  ASSERT_EQ(cold.trials.size(), 6U);
  ASSERT_EQ(warm.trials.size(), 6U);
  EXPECT_EQ(cold.statistics.n, 6U);
  EXPECT_EQ(three_decimals(cold.statistics.precision_deg), "0.046");
  // The paper prints 0.043; from its headings, printed to 0.01 deg, the std is 0.043551 and
  // rounds to 0.044 (report_test.cpp, ErrorStatistics.Table2WarmFromPrintedHeadingsIs0_04355).
  EXPECT_EQ(three_decimals(warm.statistics.precision_deg), "0.044");
  EXPECT_NEAR(warm.statistics.precision_deg, 0.0435507367, 1e-9);
  // Mean of the printed cold errors: (0.04 - 0.06 - 0.02 + 0.05 + 0.02 + 0.06) / 6 = 0.015.
  EXPECT_EQ(three_decimals(cold.statistics.mean_deg), "0.015");
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(cold.trials[i].trial_index, i);
    EXPECT_EQ(cold.trials[i].position_deg, 90.0);
    EXPECT_EQ(cold.trials[i].truth_heading_deg, 90.0);  // default truth: the position
    EXPECT_EQ(cold.trials[i].outcome, Outcome::pass);
    EXPECT_TRUE(std::isnan(cold.trials[i].slope_indicator_deg));
  }
  EXPECT_EQ(cold.trials[1].heading_deg, 89.94);
  EXPECT_NEAR(cold.trials[1].error_deg, -0.06, 1e-12);
  EXPECT_EQ(report.campaign.name, "paper-table2");
  EXPECT_TRUE(report.calibrations.empty());
  EXPECT_TRUE(report.events.empty());
}

TEST(ResultsCsv, PaperTable3GivesThePrintedPrecisionAcrossNorth) {
  const auto report = reports::read_results_csv(data_dir / "paper-table3.csv");
  ASSERT_EQ(report.series.size(), 2U);
  const auto& cold = report.series[0];
  const auto& warm = report.series[1];
  EXPECT_EQ(cold.table, "Table 3");
  EXPECT_EQ(three_decimals(cold.statistics.precision_deg), "0.033");
  EXPECT_EQ(three_decimals(warm.statistics.precision_deg), "0.025");
  // 359.96 at 0 deg is -0.04, not +359.96: the error is wrapped into (-180, 180].
  ASSERT_EQ(cold.trials.size(), 6U);
  EXPECT_NEAR(cold.trials[0].error_deg, -0.04, 1e-9);
  EXPECT_EQ(cold.trials[5].position_deg, 300.0);
  EXPECT_EQ(cold.trials[5].trial_index, 5U);
}

// ---------------------------------------------------------------------------------------------
// Files written by the test.

class ResultsCsvFile : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("results-csv-test-" + std::to_string(::getpid()) + "-" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& text) const {
    const fs::path file = dir_ / "results.csv";
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }

  /// Expects read_results_csv to refuse `text` with `location` and a reason holding `reason`.
  void expect_refused(const std::string& text, const std::string& location,
                      const std::string& reason) const {
    const fs::path file = write(text);
    try {
      (void)reports::read_results_csv(file);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const devices::InputError& e) {
      EXPECT_EQ(e.file(), file.string());
      EXPECT_EQ(e.location(), location) << e.what();
      EXPECT_THAT(e.reason(), HasSubstr(reason)) << e.what();
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ":" + location + ": "));
    }
  }

  fs::path dir_;
};

TEST_F(ResultsCsvFile, DefaultsAndColumnOrder) {
  // Any column order, a byte-order mark, spaces around fields, CRLF line ends and blank lines; the
  // optional columns' defaults (compensation none, truth = position, table = series), an explicit
  // truth, and series grouped by (series, compensation) in order of first appearance.
  const auto report = reports::read_results_csv(
      write("\xEF\xBB\xBFheading_deg, position_deg ,start,series,truth_deg,compensation\r\n"
            "10.5,10,warm,a,,\r\n"
            "\r\n"
            "20.25,20,warm,a,,temperature\r\n"
            "-179.5,180,warm,a,179.5,\r\n"
            "+1e-2,0,cold,b,,\r\n"));
  ASSERT_EQ(report.series.size(), 3U);
  const auto& a_none = report.series[0];
  EXPECT_EQ(a_none.name, "a");
  EXPECT_EQ(a_none.table, "a");
  EXPECT_EQ(a_none.compensation, CompensationSet::none);
  ASSERT_EQ(a_none.trials.size(), 2U);
  EXPECT_EQ(a_none.trials[0].truth_heading_deg, 10.0);
  EXPECT_EQ(a_none.trials[0].error_deg, 0.5);
  EXPECT_EQ(a_none.trials[1].trial_index, 1U);
  EXPECT_EQ(a_none.trials[1].truth_heading_deg, 179.5);
  // -179.5 - 179.5 = -359 wraps to +1.
  EXPECT_DOUBLE_EQ(a_none.trials[1].error_deg, 1.0);
  EXPECT_EQ(a_none.statistics.n, 2U);
  EXPECT_DOUBLE_EQ(a_none.statistics.mean_deg, 0.75);
  EXPECT_EQ(report.series[1].compensation, CompensationSet::temperature);
  EXPECT_EQ(report.series[1].trials[0].trial_index, 0U);
  EXPECT_EQ(report.series[2].name, "b");
  EXPECT_EQ(report.series[2].start, Start::cold);
  EXPECT_DOUBLE_EQ(report.series[2].trials[0].heading_deg, 0.01);
}

TEST_F(ResultsCsvFile, WriteReportTabulatesIt) {
  const auto report = reports::read_results_csv(data_dir / "paper-table3.csv");
  const auto written =
      reports::write_report(report, dir_, reports::ReportFiles{true, false, false, false});
  ASSERT_EQ(written.size(), 1U);
  EXPECT_EQ(written[0].string(), (dir_ / "report.md").string());
  EXPECT_FALSE(fs::exists(dir_ / "report.csv"));
  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("# Campaign report: paper-table3\n"));
  EXPECT_THAT(md, HasSubstr("| 1 | 0.000 | 359.960 | -0.040 | 0.010 | 0.010 | -0.050 |\n"));
  EXPECT_THAT(md, HasSubstr("| Precision (1σ) | | | 0.033 | | 0.025 | 0.048 |\n"));
}

TEST_F(ResultsCsvFile, RefusesAMissingRequiredColumn) {
  expect_refused("series,start,position_deg\nx,cold,0\n", "line 1, column heading_deg",
                 "missing required column");
}

TEST_F(ResultsCsvFile, RefusesAnUnknownColumn) {
  expect_refused("series,start,position_deg,heading_deg,pitch_deg\nx,cold,0,0,1\n",
                 "line 1, column 'pitch_deg'", "unknown column");
}

// A message quotes at most a short excerpt of the field at fault, escaped: never a whole line of
// whatever file was given, nor an escape sequence for the terminal it is printed on.
TEST_F(ResultsCsvFile, QuotesAShortEscapedExcerptOfTheFieldAtFault) {
  const std::string header = "series,start,position_deg,heading_deg\n";
  const std::string garbage = "\x1b]0;owned\x07\x1b[2J" + std::string(10000, '9');
  const auto refusal = [&](const std::string& text) {
    try {
      (void)reports::read_results_csv(write(text));
    } catch (const devices::InputError& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "accepted";
    return std::string();
  };
  // The field: at most 40 bytes of it, each control character as an escape.
  const std::string quoted = "'\\x1b]0;owned\\x07\\x1b[2J" + std::string(26, '9') + "...'";
  for (const std::string& what :
       {refusal(header + "x,cold,0," + garbage + "\n"), refusal(header + "x," + garbage + ",0,0\n"),
        refusal(header + "x,cold," + garbage + ",0\n"), refusal(garbage + "\nx\n")}) {
    EXPECT_THAT(what, HasSubstr(quoted));
    EXPECT_LT(what.size(), 400U) << what;
    EXPECT_EQ(what.find('\x1b'), std::string::npos) << what;
  }
  // A short field is quoted whole.
  EXPECT_THAT(refusal(header + "x,c\told,0,0\n"), HasSubstr("unknown start 'c\\told'"));
}

// Every row finds its series by its key, in any number of series (a file of 80,000 series once
// took 38 s, each row searching all series before it): their order is that of first appearance.
TEST_F(ResultsCsvFile, ManySeriesKeepTheOrderOfFirstAppearance) {
  std::string text = "series,start,position_deg,heading_deg,compensation\n";
  constexpr std::size_t series = 2000;
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0; i < series; ++i) {
      const std::string name = "s" + std::to_string(i);
      text += name + ",warm,0," + std::to_string(pass) + ",none\n";
      text += name + ",warm,0," + std::to_string(pass) + ",temperature\n";
    }
  }
  const auto report = reports::read_results_csv(write(text));
  ASSERT_EQ(report.series.size(), 2 * series);
  for (std::size_t i = 0; i < series; ++i) {
    const auto& none = report.series[2 * i];
    const auto& temperature = report.series[2 * i + 1];
    EXPECT_EQ(none.name, "s" + std::to_string(i));
    EXPECT_EQ(none.compensation, CompensationSet::none);
    EXPECT_EQ(temperature.name, none.name);
    EXPECT_EQ(temperature.compensation, CompensationSet::temperature);
    ASSERT_EQ(none.trials.size(), 2U);
    EXPECT_EQ(none.trials[1].trial_index, 1U);
    EXPECT_EQ(none.trials[1].heading_deg, 1.0);
  }
  // The first row of a name still fixes its start for all its sets.
  expect_refused(text + "s1999,cold,0,0,temperature+slope\n", "line 8002, column start",
                 "series 's1999' is warm on line 4000");
  // report.md groups them by table (here each series' own) in the same order, in one pass.
  reports::write_report(report, dir_, reports::ReportFiles{true, false, false, false});
  const std::string md = read_text(dir_ / "report.md");
  const auto first = md.find("### Table: s0\n");
  const auto last = md.find("### Table: s1999\n");
  ASSERT_NE(first, std::string::npos);
  ASSERT_NE(last, std::string::npos);
  EXPECT_LT(first, md.find("### Table: s1\n"));
  EXPECT_LT(md.find("### Table: s1998\n"), last);
}

TEST_F(ResultsCsvFile, RefusesABadNumber) {
  const std::string header = "series,start,position_deg,heading_deg\n";
  expect_refused(header + "x,cold,0,0.01\nx,cold,0,0.0x1\n", "line 3, column heading_deg",
                 "'0.0x1' is not a finite number");
  expect_refused(header + "x,cold,inf,0\n", "line 2, column position_deg",
                 "'inf' is not a finite number");
  expect_refused("series,start,position_deg,heading_deg,truth_deg\nx,cold,0,0,north\n",
                 "line 2, column truth_deg", "'north' is not a finite number");
}

// A byte-order mark with bare CR line ends (an old Mac spreadsheet) used to read as one line:
// "unknown column 'heading_deg\rx'".
TEST_F(ResultsCsvFile, AcceptsAByteOrderMarkWithBareCrLineEnds) {
  const auto report = reports::read_results_csv(write(
      "\xEF\xBB\xBFseries,start,position_deg,heading_deg\rx,cold,90,90.04\rx,cold,90,89.94\r"));
  ASSERT_EQ(report.series.size(), 1U);
  ASSERT_EQ(report.series[0].trials.size(), 2U);
  EXPECT_EQ(report.series[0].trials[1].heading_deg, 89.94);
}

// 1e308 used to pass as a PASS row with no error (the statistics overflowed) and a "Max |error|"
// of 5e-324.
TEST_F(ResultsCsvFile, RefusesAnAngleBeyondTwoTurns) {
  const std::string header = "series,start,position_deg,heading_deg,truth_deg\n";
  expect_refused(header + "x,cold,0,1e308,0\n", "line 2, column heading_deg",
                 "'1e308' deg is outside -720..720 deg");
  expect_refused(header + "x,cold,-1e308,0,0\n", "line 2, column position_deg", "outside");
  expect_refused(header + "x,cold,0,0,720.5\n", "line 2, column truth_deg", "outside");
  const auto report = reports::read_results_csv(write(header + "x,cold,-720,720,0\n"));
  EXPECT_EQ(report.series.at(0).trials.at(0).error_deg, 0.0);
}

TEST_F(ResultsCsvFile, RefusesInvalidUtf8WithItsLineAndOffset) {
  expect_refused("series,start,position_deg,heading_deg\nposici\xF3n,cold,0,0\n", "line 2",
                 "an invalid UTF-8 byte 0xf3 at byte offset 44");
}

TEST_F(ResultsCsvFile, RefusesASeriesOrTableThatIsNoTitle) {
  const std::string header = "series,start,position_deg,heading_deg,table\n";
  expect_refused(header + std::string(101, 's') + ",cold,0,0,\n", "line 2, column series",
                 "the series' name is 101 characters long, longer than 100");
  expect_refused(header +
                     "x,cold,0,0,a\x7F"
                     "b\n",
                 "line 2, column table",
                 "the table's title holds a control character at byte offset 1");
}

TEST_F(ResultsCsvFile, RefusesAnUnknownStartOrCompensation) {
  expect_refused("series,start,position_deg,heading_deg\nx,cold,0,0\nx,hot,0,0\n",
                 "line 3, column start", "unknown start 'hot' (cold or warm)");
  expect_refused("series,start,position_deg,heading_deg,compensation\nx,cold,0,0,slope\n",
                 "line 2, column compensation", "unknown compensation 'slope'");
}

TEST_F(ResultsCsvFile, RefusesAnEmptySeriesOrNoRows) {
  expect_refused("series,start,position_deg,heading_deg\n,cold,0,0\n", "line 2, column series",
                 "empty field");
  expect_refused("series,start,position_deg,heading_deg\n", "line 2", "no trials");
  expect_refused("series,start,position_deg,heading_deg\n\n\n", "line 4", "no trials");
  expect_refused("", "line 1", "empty file");
  expect_refused(" \n", "line 1", "empty file");
}

TEST_F(ResultsCsvFile, RefusesTheWrongFieldCount) {
  // A comma inside a field (no quoting) shows as one field too many.
  expect_refused("series,start,position_deg,heading_deg\nx,cold,0,0\n\"x,y\",cold,0,0\n", "line 3",
                 "5 fields where the header has 4");
  expect_refused("series,start,position_deg,heading_deg\nx,cold,0\n", "line 2",
                 "3 fields where the header has 4");
}

TEST_F(ResultsCsvFile, RefusesASeriesThatChangesStartOrTable) {
  expect_refused("series,start,position_deg,heading_deg\nx,cold,0,0\nx,warm,0,0\n",
                 "line 3, column start", "series 'x' is cold on line 2");
  expect_refused(
      "series,start,position_deg,heading_deg,table,compensation\nx,cold,0,0,T2,none\n"
      "x,cold,0,0,T3,temperature\n",
      "line 3, column table", "series 'x' is in table 'T2' on line 2");
}

TEST_F(ResultsCsvFile, RefusesARepeatedOrEmptyColumnName) {
  expect_refused("series,start,position_deg,heading_deg,start\nx,cold,0,0,cold\n",
                 "line 1, column start", "column named twice");
  expect_refused("series,start,position_deg,heading_deg,\nx,cold,0,0,\n", "line 1, column 5",
                 "empty column name");
}

TEST(ResultsCsv, RefusesAMissingFile) {
  EXPECT_THROW((void)reports::read_results_csv("/nonexistent/results.csv"), devices::InputError);
}

}  // namespace
