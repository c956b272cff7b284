#include "reports/report.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "alignment/units.hpp"
#include "devices/text.hpp"
#include "procedures/calibration.hpp"
#include "reports/realign.hpp"
#include "tests/text.hpp"

namespace {

using test_text::read_text;
using test_text::three_decimals;

namespace fs = std::filesystem;
using procedures::CompensationSet;
using procedures::Outcome;
using procedures::Start;
using testing::HasSubstr;
using testing::Not;

/// A stored step as a run begins it: nothing done yet, nothing of what schema version 5 adds.
procedures::StepRecord step(std::size_t index, std::string name, std::string kind,
                            std::size_t total_trials) {
  procedures::StepRecord s;
  s.index = index;
  s.name = std::move(name);
  s.kind = std::move(kind);
  s.total_trials = total_trials;
  return s;
}

// The paper's Tables 2 and 3 (after compensation): headings [deg] of six cold and six warm
// starts, at 90 deg (Table 2) and at 0, 60, ..., 300 deg (Table 3), printed to 0.01 deg.
constexpr double table2_cold[] = {90.04, 89.94, 89.98, 90.05, 90.02, 90.06};
constexpr double table2_warm[] = {90.05, 90.03, 89.98, 90.04, 89.95, 89.96};
constexpr double table3_positions[] = {0.0, 60.0, 120.0, 180.0, 240.0, 300.0};
constexpr double table3_cold[] = {359.96, 60.02, 120.03, 180.05, 240.02, 299.98};
constexpr double table3_warm[] = {0.01, 60.03, 119.98, 180.01, 239.97, 300.03};

// Heading - truth wrapped into (-180, 180], as the runner stores it.
double wrapped_error(double heading_deg, double truth_deg) {
  double error = std::fmod(heading_deg - truth_deg, 360.0);
  if (error > 180.0) error -= 360.0;
  if (error <= -180.0) error += 360.0;
  return error;
}

std::vector<double> errors_of(const double (&headings)[6], const double (&truths)[6]) {
  std::vector<double> errors;
  for (std::size_t i = 0; i < 6; ++i) {
    errors.push_back(wrapped_error(headings[i], truths[i]));
  }
  return errors;
}

constexpr double at_90[] = {90.0, 90.0, 90.0, 90.0, 90.0, 90.0};

// ---------------------------------------------------------------------------------------------
// error_statistics: numbers only.

TEST(ErrorStatistics, ReproducesThePapersPrintedPrecision) {
  // Table 2 cold and Table 3: the sample std (n - 1) of the printed headings prints as the
  // paper's precision row.
  EXPECT_EQ(three_decimals(reports::error_statistics(errors_of(table2_cold, at_90)).precision_deg),
            "0.046");
  EXPECT_EQ(three_decimals(
                reports::error_statistics(errors_of(table3_cold, table3_positions)).precision_deg),
            "0.033");
  EXPECT_EQ(three_decimals(
                reports::error_statistics(errors_of(table3_warm, table3_positions)).precision_deg),
            "0.025");
}

TEST(ErrorStatistics, Table2WarmFromPrintedHeadingsIs0_04355) {
  // The paper prints 0.043. Its headings are printed to 0.01 deg, so each may be off by up to
  // 0.005 deg; that moves a sample std of six by up to 0.005 sqrt(6/5) = 0.0055 deg, and the
  // paper's precision (from its unrounded headings) may well be below 0.0435. From the
  // printed headings the std is 0.043551, which rounds to 0.044.
  const auto s = reports::error_statistics(errors_of(table2_warm, at_90));
  EXPECT_EQ(s.n, 6U);
  // The printed headings are exact to 1e-12 deg as doubles; the std inherits that.
  EXPECT_NEAR(s.precision_deg, 0.0435507367, 1e-9);
  EXPECT_NEAR(s.mean_deg, 0.01 / 6.0, 1e-12);
  EXPECT_NEAR(s.max_abs_deg, 0.05, 1e-12);
  EXPECT_EQ(three_decimals(s.precision_deg), "0.044");
}

TEST(ErrorStatistics, HandComputedCase) {
  // Mean 1; deviations 0, -3, 3; sum of squares 18 over n - 1 = 2 is 9: std 3. Max |e| is 4
  // although the largest deviation is 3 and the most negative error is -2.
  const double errors[] = {1.0, -2.0, 4.0};
  const auto s = reports::error_statistics(errors);
  EXPECT_EQ(s.n, 3U);
  EXPECT_DOUBLE_EQ(s.mean_deg, 1.0);
  EXPECT_DOUBLE_EQ(s.precision_deg, 3.0);
  EXPECT_DOUBLE_EQ(s.max_abs_deg, 4.0);
}

TEST(ErrorStatistics, NegativeErrorCanBeTheLargest) {
  const double errors[] = {0.1, -0.3};
  EXPECT_DOUBLE_EQ(reports::error_statistics(errors).max_abs_deg, 0.3);
}

TEST(ErrorStatistics, OneErrorHasNoPrecision) {
  const double errors[] = {-0.27};
  const auto s = reports::error_statistics(errors);
  EXPECT_EQ(s.n, 1U);
  EXPECT_DOUBLE_EQ(s.mean_deg, -0.27);
  EXPECT_EQ(s.precision_deg, 0.0);
  EXPECT_DOUBLE_EQ(s.max_abs_deg, 0.27);
}

TEST(ErrorStatistics, NoErrorsGiveZeros) {
  const auto s = reports::error_statistics({});
  EXPECT_EQ(s.n, 0U);
  EXPECT_EQ(s.mean_deg, 0.0);
  EXPECT_EQ(s.precision_deg, 0.0);
  EXPECT_EQ(s.max_abs_deg, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Scratch directory, removed afterwards.

class ScratchDir : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("report-test-" + std::to_string(::getpid()) + "-" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Every entry of `dir` by name: a leftover temporary file shows here.
  static std::set<std::string> entries(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir)) {
      names.insert(entry.path().filename().string());
    }
    return names;
  }

  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// write_report from a report built by hand (no store).

reports::SeriesReport table3_series(Start start, const double (&headings)[6]) {
  reports::SeriesReport series;
  series.name = start == Start::cold ? "circle-cold" : "circle-warm";
  series.table = "Table 3";
  series.start = start;
  series.compensation = CompensationSet::temperature_slope;
  std::vector<double> errors;
  for (std::size_t i = 0; i < 6; ++i) {
    reports::TrialRow row;
    row.trial_index = i;
    row.position_deg = table3_positions[i];
    row.truth_heading_deg = table3_positions[i];
    row.heading_deg = headings[i];
    row.error_deg = wrapped_error(headings[i], table3_positions[i]);
    errors.push_back(row.error_deg);
    series.trials.push_back(row);
  }
  series.statistics = reports::error_statistics(errors);
  return series;
}

using WriteReport = ScratchDir;

TEST_F(WriteReport, PrintsTable3AsThePaperDoes) {
  reports::CampaignReport report;
  report.campaign.id = 7;
  report.campaign.name = "table-3";
  report.series = {table3_series(Start::cold, table3_cold),
                   table3_series(Start::warm, table3_warm)};
  reports::write_report(report, dir_);

  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("# Campaign report: table-3\n"));
  EXPECT_THAT(md, HasSubstr("### Table: Table 3\n"));
  EXPECT_THAT(md, HasSubstr("#### Compensation: temperature+slope\n"));
  // A full circle: the rows carry their position; cold and warm side by side, then their
  // difference.
  EXPECT_THAT(md, HasSubstr("| Trial | Position (deg) | Cold heading (deg) | Cold error (deg) | "
                            "Warm heading (deg) | Warm error (deg) | Cold − warm (deg) |\n"));
  EXPECT_THAT(md, HasSubstr("| 1 | 0.000 | 359.960 | -0.040 | 0.010 | 0.010 | -0.050 |\n"));
  EXPECT_THAT(md, HasSubstr("| 6 | 300.000 | 299.980 | -0.020 | 300.030 | 0.030 | -0.050 |\n"));
  // The differences -0.05 -0.01 0.05 0.04 0.05 -0.05: mean 0.005, sample deviation
  // sqrt(0.01155 / 5) = 0.048, largest 0.05.
  EXPECT_THAT(md, HasSubstr("| n (PASS) | | | 6 | | 6 | 6 |\n"));
  EXPECT_THAT(md, HasSubstr("| Mean error | | | 0.010 | | 0.005 | 0.005 |\n"));
  EXPECT_THAT(md, HasSubstr("| Precision (1σ) | | | 0.033 | | 0.025 | 0.048 |\n"));
  EXPECT_THAT(md, HasSubstr("| Max \\|error\\| | | | 0.050 | | 0.030 | 0.050 |\n"));
  // Against the default 0.05 deg both series pass: |mean| and precision are within it.
  EXPECT_THAT(md, HasSubstr("| Verdict (±0.050) | | | PASS | | PASS | |\n"));
  EXPECT_EQ(entries(dir_), (std::set<std::string>{"figures", "report.csv", "report.html",
                                                  "report.json", "report.md"}));
}

TEST_F(WriteReport, JudgesEachSeriesAgainstTheAccuracy) {
  reports::CampaignReport report;
  report.series = {table3_series(Start::cold, table3_cold),
                   table3_series(Start::warm, table3_warm)};
  // The cold series' precision is 0.033 and the warm one's 0.025: 0.03 fails the cold one only.
  report.accuracy_deg = 0.03;
  reports::write_report(report, dir_, reports::ReportFiles{true, false, false, true});
  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("| Verdict (±0.030) | | | FAIL | | PASS | |\n"));
  const auto json = nlohmann::json::parse(read_text(dir_ / "report.json"));
  EXPECT_EQ(json["campaign"]["accuracy_deg"], 0.03);
  EXPECT_EQ(json["series"][0]["verdict"], "FAIL");
  EXPECT_EQ(json["series"][1]["verdict"], "PASS");
  EXPECT_EQ(reports::series_verdict(reports::ErrorStatistics{}, 1.0), Outcome::fail)
      << "a series without a PASS trial never passes";
}

// Names from the store are shown as text in every report: Markdown in a series name must not
// become an image that loads from the network (report.html opens offline), nor raw HTML; bytes
// stored before text was checked do not stop report.json (it is written with U+FFFD instead).
TEST_F(WriteReport, ShowsHostileNamesAsTextAndLoadsNothingFromTheNetwork) {
  const std::string image = "![x](http://evil.example/x.png)";
  const std::string link = "[click](http://evil.example/)";
  const std::string script = "<script>alert(1)</script>";
  reports::CampaignReport report;
  report.campaign.name = "c *bold* _em_ `code` ~~del~~";
  report.campaign.state = procedures::CampaignState::error;
  report.campaign.message = link + " &amp; caf\xE9";
  report.series = {table3_series(Start::cold, table3_cold),
                   table3_series(Start::warm, table3_warm)};
  report.series[0].name = image;
  report.series[0].table = script;
  report.series[1].table = script;
  procedures::EventRecord event;
  event.kind = "fault";
  event.message = "<img src=http://evil.example/y.png> \xFF";
  report.events.push_back(event);
  reports::write_report(report, dir_);

  const std::string html = read_text(dir_ / "report.html");
  EXPECT_THAT(html, Not(HasSubstr("<img")));
  EXPECT_THAT(html, Not(HasSubstr("<script")));
  EXPECT_THAT(html, Not(HasSubstr("<a ")));
  EXPECT_THAT(html, Not(HasSubstr("<em>")));
  EXPECT_THAT(html, Not(HasSubstr("<strong>")));
  EXPECT_THAT(html, Not(HasSubstr("<code>")));
  // Each name as it was written, as text.
  EXPECT_THAT(html, HasSubstr(image + " (cold)"));
  EXPECT_THAT(html, HasSubstr("&lt;script&gt;alert(1)&lt;/script&gt;"));
  EXPECT_THAT(html, HasSubstr(link + " &amp;amp; caf\xEF\xBF\xBD"));
  EXPECT_THAT(html, HasSubstr("c *bold* _em_ `code` ~~del~~"));
  // The only URLs left are the SVG namespace the report writes itself, never loaded.
  std::string rest = html;
  for (const std::string shown :
       {"http://evil.example/x.png", "http://evil.example/)", "http://evil.example/y.png"}) {
    for (auto at = rest.find(shown); at != std::string::npos; at = rest.find(shown))
      rest.erase(at, shown.size());
  }
  for (auto at = rest.find("http"); at != std::string::npos; at = rest.find("http", at + 1))
    EXPECT_EQ(rest.compare(at, 26, "http://www.w3.org/2000/svg"), 0) << rest.substr(at, 60);
  EXPECT_THAT(html, Not(HasSubstr("src=\"http")));
  EXPECT_THAT(html, Not(HasSubstr("href=\"http")));
  EXPECT_FALSE(devices::find_text_fault(html)) << "report.html is not valid UTF-8";

  const std::string md = read_text(dir_ / "report.md");
  EXPECT_FALSE(devices::find_text_fault(md)) << "report.md is not valid UTF-8";
  report.series[1].name = "warm \xFF";
  reports::write_report(report, dir_, reports::ReportFiles{false, false, true, false});
  EXPECT_THAT(read_text(dir_ / "report.csv"), HasSubstr(",warm \xEF\xBF\xBD,"));
  const auto json = nlohmann::json::parse(read_text(dir_ / "report.json"));
  EXPECT_EQ(json["events"][0]["message"], "<img src=http://evil.example/y.png> \xEF\xBF\xBD");
  EXPECT_EQ(json["series"][0]["name"], image);
}

// An ERROR or ABORTED row is no result: whatever numbers its alignment holds (a failed
// alignment's heading of 0), the re-alignment report shows its outcome, no error and no
// difference, in report.md and in report.csv, while PASS and FAIL rows keep theirs.
TEST_F(WriteReport, RealignShowsErrorRowsAsTheirOutcomeWithoutADifference) {
  reports::RealignReport report;
  report.campaign.id = 3;
  report.campaign.name = "errors";
  reports::SeriesReport stored;
  stored.name = "warm";
  stored.table = "warm";
  const Outcome outcomes[] = {Outcome::pass, Outcome::error, Outcome::aborted, Outcome::fail};
  // What an ERROR or ABORTED alignment stores: zeros, not a heading.
  const double headings[] = {90.01, 0.0, 0.0, 90.04};
  const double errors[] = {0.01, 0.0, 0.0, 0.04};
  for (std::size_t i = 0; i < 4; ++i) {
    reports::TrialRow row;
    row.trial_index = i;
    row.position_deg = row.truth_heading_deg = 90.0;
    row.heading_deg = headings[i];
    row.error_deg = errors[i];
    row.slope_indicator_deg = 0.0;
    row.outcome = outcomes[i];
    stored.trials.push_back(row);
  }
  reports::SeriesReport realigned = stored;
  realigned.trials[0].heading_deg = 90.02;
  realigned.trials[0].error_deg = 0.02;
  // Re-aligned, the FAIL trial's alignment fails: ERROR now, with zeros again.
  realigned.trials[3].outcome = Outcome::error;
  realigned.trials[3].heading_deg = realigned.trials[3].error_deg = 0.0;
  report.stored = {stored};
  report.realigned = {realigned};
  reports::write_realign_report(report, dir_);

  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("| 1 | 90.000 | 90.000 | 90.010 | 90.020 | 0.010 | 0.020 | 0.010 |\n"));
  EXPECT_THAT(md, HasSubstr("| 2 | 90.000 | 90.000 | ERROR | ERROR | | | |\n"));
  EXPECT_THAT(md, HasSubstr("| 3 | 90.000 | 90.000 | ABORTED | ABORTED | | | |\n"));
  EXPECT_THAT(md, HasSubstr("| 4 | 90.000 | 90.000 | 90.040 (FAIL) | ERROR | 0.040 | | |\n"));
  EXPECT_THAT(md, Not(HasSubstr("0.000 (ERROR)")));

  const std::string csv = read_text(dir_ / "report.csv");
  EXPECT_THAT(csv, HasSubstr(",1,90,90,,,ERROR,,,,ERROR,no-set\n"));
  EXPECT_THAT(csv, HasSubstr(",2,90,90,,,ABORTED,,,,ABORTED,no-set\n"));
  EXPECT_THAT(csv, HasSubstr(",3,90,90,90.04,0.04,FAIL,,,,ERROR,no-set\n"));
  EXPECT_THAT(csv, HasSubstr(",0,90,90,90.01,0.01,PASS,90.02,0.02,0,PASS,no-set\n"));
}

TEST_F(WriteReport, CreatesItsDirectory) {
  reports::write_report(reports::CampaignReport{}, dir_ / "a" / "b");
  EXPECT_EQ(
      entries(dir_ / "a" / "b"),
      (std::set<std::string>{"figures", "report.csv", "report.html", "report.json", "report.md"}));
}

TEST_F(WriteReport, NamesTheFileItCannotWriteAndLeavesNoTemporary) {
  // A directory in the way of report.csv: the rename over it fails, whoever runs the test
  // (permission bits would not stop root).
  fs::create_directories(dir_ / "report.csv" / "occupied");
  try {
    reports::write_report(reports::CampaignReport{}, dir_);
    FAIL() << "write_report wrote over a directory";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr((dir_ / "report.csv").string()));
  }
  EXPECT_EQ(entries(dir_),
            (std::set<std::string>{"figures", "report.csv", "report.html", "report.md"}));
}

// ---------------------------------------------------------------------------------------------
// build_report and write_report over a real store.

procedures::SeriesStep series_step(const std::string& name, const std::string& table, Start start) {
  procedures::SeriesStep step;
  step.name = name;
  step.table = table;
  step.start = start;
  step.compensation = {CompensationSet::none, CompensationSet::temperature_slope};
  return step;
}

// One alignment of a trial at `truth_deg` that found `heading_deg`.
procedures::AlignmentRecord alignment_of(CompensationSet set, double heading_deg, double truth_deg,
                                         Outcome outcome = Outcome::pass) {
  procedures::AlignmentRecord a;
  a.compensation = set;
  a.outcome = outcome;
  a.heading_deg = heading_deg;
  a.heading_error_deg = wrapped_error(heading_deg, truth_deg);
  a.heading_sigma_deg = 0.02;
  // A cold start's uncompensated heading carries the ramp term (docs/alignment.md).
  a.slope_indicator_deg = set == CompensationSet::none ? 0.3 : 0.001;
  return a;
}

/// A store holding one campaign shaped like the paper's: Table 2 cold and warm at 90 deg with
/// two compensation sets each, a short table with a FAIL alignment, an ERROR trial and
/// series of different lengths, an align step, a calibration and events.
class StoreReport : public ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    store_ = std::make_unique<procedures::Store>(dir_ / "bench.sqlite");
    procedures::CampaignRecord record;
    record.name = "paper-tables";
    record.file = "configs/campaigns/paper.yaml";
    record.text = "name: paper-tables\n";
    record.bench_file = "configs/bench.sim.yaml";
    record.imu_serial = "IMU-42";
    record.software_version = "0.1.0 (commit 0123456789ab)";
    id_ = store_->create_campaign(
        record, {step(0, "soak", "soak", 0), step(1, "cold-90", "series", 6),
                 step(2, "warm-90", "series", 6), step(3, "cold-short", "series", 2),
                 step(4, "warm-faults", "series", 3), step(5, "spot-check", "align", 1),
                 step(6, "temp-cal", "calibrate-temperature", 1)});
    for (std::size_t i = 0; i < 6; ++i) {
      // Uncompensated cold starts carry the paper's ~0.27 deg (Table 1); compensated ones are
      // Table 2.
      add_trial(1, "cold-90", Start::cold, i, 90.0,
                {alignment_of(CompensationSet::none, table2_cold[i] + 0.27, 90.0),
                 alignment_of(CompensationSet::temperature_slope, table2_cold[i], 90.0)});
      add_trial(2, "warm-90", Start::warm, i, 90.0,
                {alignment_of(CompensationSet::none, table2_warm[i], 90.0),
                 alignment_of(CompensationSet::temperature_slope, table2_warm[i], 90.0)});
    }
    add_trial(3, "cold-short", Start::cold, 0, 20.0,
              {alignment_of(CompensationSet::temperature_slope, 20.01, 20.0)});
    add_trial(3, "cold-short", Start::cold, 1, 20.0,
              {alignment_of(CompensationSet::temperature_slope, 19.98, 20.0)});
    add_trial(4, "warm-faults", Start::warm, 0, 20.0,
              {alignment_of(CompensationSet::temperature_slope, 20.02, 20.0)});
    add_trial(4, "warm-faults", Start::warm, 1, 20.0,
              {alignment_of(CompensationSet::temperature_slope, 20.3, 20.0, Outcome::fail)});
    add_trial(4, "warm-faults", Start::warm, 2, 20.0, {}, Outcome::error);
    add_trial(5, "spot-check", Start::warm, 0, 45.0,
              {alignment_of(CompensationSet::none, 45.0 + 0.1 + 0.2, 45.0)});

    procedures::CoefficientSet set;
    set.imu_serial = "IMU-42";
    set.kind = procedures::CoefficientKind::temperature;
    set.campaign_id = id_;
    set.source = "campaign 1, step temp-cal";
    for (std::size_t axis = 0; axis < 3; ++axis) {
      procedures::AxisCoefficients coefficients;
      coefficients.axis = axis;
      // 500 micro-g, -2 micro-g/deg C, 0.03 and -1e-4 micro-g/deg C^i, in m/s^2.
      const double ug = 1e-6 * alignment::g0;
      coefficients.cubic.k = {500.0 * ug, -2.0 * ug, 0.03 * ug, -1e-4 * ug};
      coefficients.cubic.x_min = -40.0;
      coefficients.cubic.x_max = 60.0;
      coefficients.cubic.rms_residual = 2.5 * ug;
      coefficients.cubic.max_residual = 7.0 * ug;
      coefficients.cubic.points = 1000 + axis;
      set.axes.push_back(coefficients);
    }
    store_->add_coefficients(set);
    store_->add_event(id_, 10.5, "step", "cold-90 started");
    store_->add_event(id_, 7200.25, "fault", "turntable | timeout");
    store_->add_event(id_, 7300.0, "suspend", "the bench made safe");
    store_->add_event(id_, 7400.0, "trial", "cold-90 trial 2 repeated: the window lost 3 samples");
    store_->finish_campaign(id_, procedures::CampaignState::complete, "", 86400.5, 12.25);

    plan_.name = "paper-tables";
    plan_.steps.emplace_back(procedures::SoakStep{});
    plan_.steps.emplace_back(series_step("cold-90", "Table 2", Start::cold));
    plan_.steps.emplace_back(series_step("warm-90", "Table 2", Start::warm));
    plan_.steps.emplace_back(series_step("cold-short", "Faults", Start::cold));
    plan_.steps.emplace_back(series_step("warm-faults", "Faults", Start::warm));
    procedures::AlignStep spot;
    spot.name = "spot-check";
    plan_.steps.emplace_back(spot);
  }

  void add_trial(std::size_t step, const std::string& name, Start start, std::size_t index,
                 double position_deg, std::vector<procedures::AlignmentRecord> alignments,
                 Outcome outcome = Outcome::pass) {
    procedures::TrialRecord trial;
    trial.campaign_id = id_;
    trial.step_index = step;
    trial.trial_index = index;
    trial.step_name = name;
    trial.start = start;
    trial.outcome = outcome;
    trial.position_deg[0] = position_deg;
    trial.position_deg[1] = 0.5;
    trial.position_deg[2] = -0.25;
    trial.truth_heading_deg = position_deg;
    trial.alignments = std::move(alignments);
    store_->add_trial(trial);
  }

  std::unique_ptr<procedures::Store> store_;
  std::int64_t id_ = 0;
  procedures::Campaign plan_;
};

TEST_F(StoreReport, SeriesInStepThenCompensationOrder) {
  const auto report = reports::build_report(*store_, id_, {.campaign = &plan_});
  std::vector<std::string> order;
  for (const auto& s : report.series) {
    order.push_back(s.name + "/" + procedures::to_string(s.compensation) + "/" + s.table);
  }
  // Every series step lists both sets; the align step is a series of one.
  EXPECT_THAT(
      order, testing::ElementsAre("cold-90/none/Table 2", "cold-90/temperature+slope/Table 2",
                                  "warm-90/none/Table 2", "warm-90/temperature+slope/Table 2",
                                  "cold-short/none/Faults", "cold-short/temperature+slope/Faults",
                                  "warm-faults/none/Faults", "warm-faults/temperature+slope/Faults",
                                  "spot-check/none/spot-check"));
  EXPECT_EQ(report.calibrations.size(), 1U);
  EXPECT_EQ(report.events.size(), 4U);
  EXPECT_EQ(report.campaign.state, procedures::CampaignState::complete);
}

TEST_F(StoreReport, StatisticsCountPassRowsOnly) {
  const auto report = reports::build_report(*store_, id_, {.campaign = &plan_});
  const auto& faults = report.series[7];  // warm-faults, temperature+slope
  ASSERT_EQ(faults.trials.size(), 3U);
  EXPECT_EQ(faults.trials[1].outcome, Outcome::fail);
  EXPECT_DOUBLE_EQ(faults.trials[1].heading_deg, 20.3);
  // The ERROR trial has no alignment: listed, with no values.
  EXPECT_EQ(faults.trials[2].outcome, Outcome::error);
  EXPECT_TRUE(std::isnan(faults.trials[2].heading_deg));
  EXPECT_EQ(faults.statistics.n, 1U);
  EXPECT_NEAR(faults.statistics.mean_deg, 0.02, 1e-12);
  EXPECT_EQ(faults.statistics.precision_deg, 0.0);
  // Its "none" series has only the ERROR trial, and no statistics.
  // Its "none" series: the campaign asked for it, no trial has it. Rows that were not aligned
  // are ERROR, never a result.
  const auto& none = report.series[6];
  ASSERT_EQ(none.trials.size(), 3U);
  for (const auto& row : none.trials) {
    EXPECT_EQ(row.outcome, Outcome::error);
    EXPECT_TRUE(std::isnan(row.heading_deg));
  }
  EXPECT_EQ(none.statistics.n, 0U);
}

TEST_F(StoreReport, WithoutTheCampaignTablesAreStepNames) {
  const auto report = reports::build_report(*store_, id_);
  std::vector<std::string> order;
  for (const auto& s : report.series) {
    order.push_back(s.name + "/" + procedures::to_string(s.start) + "/" +
                    procedures::to_string(s.compensation) + "/" + s.table);
  }
  // Sets and starts come from the stored trials: cold-short only aligned compensated.
  EXPECT_THAT(order, testing::ElementsAre(
                         "cold-90/cold/none/cold-90", "cold-90/cold/temperature+slope/cold-90",
                         "warm-90/warm/none/warm-90", "warm-90/warm/temperature+slope/warm-90",
                         "cold-short/cold/temperature+slope/cold-short",
                         "warm-faults/warm/temperature+slope/warm-faults",
                         "spot-check/warm/none/spot-check"));
}

TEST_F(StoreReport, UnknownCampaignThrows) {
  EXPECT_THROW(reports::build_report(*store_, id_ + 100), std::runtime_error);
}

TEST_F(StoreReport, JsonHasTheRequiredShapeAndExactValues) {
  reports::write_report(reports::build_report(*store_, id_, {.campaign = &plan_}), dir_ / "out");
  // Not const: a missing key or index then reads as null and fails its check, where a const
  // json's operator[] would be undefined behaviour.
  auto json = nlohmann::json::parse(read_text(dir_ / "out" / "report.json"));

  const auto keys = [](const nlohmann::json& object) {
    std::set<std::string> names;
    for (const auto& item : object.items()) {
      names.insert(item.key());
    }
    return names;
  };
  using Keys = std::set<std::string>;
  ASSERT_EQ(keys(json),
            (Keys{"campaign", "series", "calibrations", "characterisation", "events", "missing"}));
  // No recordings here: a characterisation with nothing in it, and its keys.
  EXPECT_EQ(keys(json["characterisation"]),
            (Keys{"imu_serial", "static_records", "repeatability"}));
  EXPECT_TRUE(json["characterisation"]["static_records"].empty());
  EXPECT_TRUE(json["characterisation"]["repeatability"].empty());
  // This test's campaign record keeps none of a run's framing, site or accuracy: said.
  ASSERT_TRUE(json["missing"].is_array());
  EXPECT_FALSE(json["missing"].empty());

  auto& campaign = json["campaign"];
  ASSERT_EQ(keys(campaign), (Keys{"id", "name", "state", "file", "imu_serial", "software_version",
                                  "bench_duration_s", "wall_duration_s", "accuracy_deg"}));
  EXPECT_EQ(campaign["id"], id_);
  EXPECT_EQ(campaign["name"], "paper-tables");
  EXPECT_EQ(campaign["state"], "complete");
  EXPECT_EQ(campaign["file"], "configs/campaigns/paper.yaml");
  EXPECT_EQ(campaign["imu_serial"], "IMU-42");
  EXPECT_EQ(campaign["software_version"], "0.1.0 (commit 0123456789ab)");
  EXPECT_EQ(campaign["bench_duration_s"].get<double>(), 86400.5);
  EXPECT_EQ(campaign["wall_duration_s"].get<double>(), 12.25);

  ASSERT_EQ(json["series"].size(), 9U);
  const Keys series_keys{"name", "table",          "start",         "compensation",      "trials",
                         "n",    "mean_error_deg", "precision_deg", "max_abs_error_deg", "verdict"};
  // Keys are only ever added (readers of older reports keep working): the indicator's sigma,
  // its ramp flag and the compensation's note came with the slope-bias work, eq. 16's verdict
  // with its warm-up argument.
  const Keys trial_keys{"trial",
                        "position_deg",
                        "middle_deg",
                        "inner_deg",
                        "truth_heading_deg",
                        "heading_deg",
                        "error_deg",
                        "slope_indicator_deg",
                        "slope_indicator_sigma_deg",
                        "ramp_left",
                        "note",
                        "slope_use",
                        "outcome"};
  for (auto& series : json["series"]) {
    ASSERT_EQ(keys(series), series_keys);
    for (auto& trial : series["trials"]) {
      ASSERT_EQ(keys(trial), trial_keys);
    }
  }

  auto& cold = json["series"][1];
  EXPECT_EQ(cold["name"], "cold-90");
  EXPECT_EQ(cold["table"], "Table 2");
  EXPECT_EQ(cold["start"], "cold");
  EXPECT_EQ(cold["compensation"], "temperature+slope");
  EXPECT_EQ(cold["n"], 6);
  const auto expected = reports::error_statistics(errors_of(table2_cold, at_90));
  EXPECT_EQ(cold["mean_error_deg"].get<double>(), expected.mean_deg);
  EXPECT_EQ(cold["precision_deg"].get<double>(), expected.precision_deg);
  EXPECT_EQ(cold["max_abs_error_deg"].get<double>(), expected.max_abs_deg);
  ASSERT_EQ(cold["trials"].size(), 6U);
  auto& first = cold["trials"][0];
  EXPECT_EQ(first["trial"], 0);
  EXPECT_EQ(first["position_deg"].get<double>(), 90.0);
  EXPECT_EQ(first["middle_deg"].get<double>(), 0.5);
  EXPECT_EQ(first["inner_deg"].get<double>(), -0.25);
  EXPECT_EQ(first["truth_heading_deg"].get<double>(), 90.0);
  EXPECT_EQ(first["heading_deg"].get<double>(), 90.04);
  EXPECT_EQ(first["error_deg"].get<double>(), wrapped_error(90.04, 90.0));
  EXPECT_EQ(first["slope_indicator_deg"].get<double>(), 0.001);
  EXPECT_EQ(first["outcome"], "PASS");

  // Full double precision: 45 + 0.1 + 0.2 is not a short decimal.
  auto& spot = json["series"][8]["trials"][0];
  EXPECT_EQ(spot["heading_deg"].get<double>(), 45.0 + 0.1 + 0.2);
  // No alignment: null, not a number.
  auto& error_trial = json["series"][7]["trials"][2];
  EXPECT_EQ(error_trial["outcome"], "ERROR");
  EXPECT_TRUE(error_trial["heading_deg"].is_null());
  EXPECT_TRUE(error_trial["error_deg"].is_null());
  EXPECT_EQ(json["series"][7]["trials"][1]["outcome"], "FAIL");

  ASSERT_EQ(json["calibrations"].size(), 1U);
  auto& calibration = json["calibrations"][0];
  ASSERT_EQ(keys(calibration), (Keys{"kind", "imu_serial", "source", "axes"}));
  EXPECT_EQ(calibration["kind"], "temperature");
  EXPECT_EQ(calibration["imu_serial"], "IMU-42");
  EXPECT_EQ(calibration["source"], "campaign 1, step temp-cal");
  ASSERT_EQ(calibration["axes"].size(), 3U);
  const auto stored = store_->campaign_coefficients(id_).front();
  for (std::size_t i = 0; i < 3; ++i) {
    auto& axis = calibration["axes"][i];
    ASSERT_EQ(keys(axis), (Keys{"axis", "coefficients", "x_min", "x_max", "rms_residual",
                                "max_residual", "points"}));
    const auto& cubic = stored.axes[i].cubic;
    EXPECT_EQ(axis["axis"], std::string(1, static_cast<char>('x' + i)));
    EXPECT_EQ(axis["coefficients"].get<std::vector<double>>(),
              std::vector<double>(cubic.k.begin(), cubic.k.end()));
    EXPECT_EQ(axis["x_min"].get<double>(), -40.0);
    EXPECT_EQ(axis["x_max"].get<double>(), 60.0);
    EXPECT_EQ(axis["rms_residual"].get<double>(), cubic.rms_residual);
    EXPECT_EQ(axis["max_residual"].get<double>(), cubic.max_residual);
    EXPECT_EQ(axis["points"], 1000 + i);
  }

  ASSERT_EQ(json["events"].size(), 4U);
  auto& event = json["events"][1];
  ASSERT_EQ(keys(event), (Keys{"id", "wall_utc", "bench_time_s", "kind", "message"}));
  EXPECT_EQ(event["bench_time_s"].get<double>(), 7200.25);
  EXPECT_EQ(event["kind"], "fault");
  EXPECT_EQ(event["message"], "turntable | timeout");
}

TEST_F(StoreReport, CsvHasOneRowPerTrialAlignment) {
  reports::write_report(reports::build_report(*store_, id_, {.campaign = &plan_}), dir_);
  std::istringstream csv(read_text(dir_ / "report.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line,
            "campaign_id,series,table,start,compensation,trial,position_deg,middle_deg,inner_deg,"
            "truth_heading_deg,heading_deg,error_deg,slope_indicator_deg,outcome,slope_use");
  std::vector<std::string> rows;
  while (std::getline(csv, line))
    rows.push_back(line);
  // 2 x 6 + 2 x 6 (Table 2), 2 x 2 + 2 x 3 (Faults), 1 (spot-check).
  ASSERT_EQ(rows.size(), 35U);
  const std::string id = std::to_string(id_);
  EXPECT_EQ(rows[6], id + ",cold-90,Table 2,cold,temperature+slope,0,90,0.5,-0.25,90,90.04," +
                         "0.04000000000000625,0.001,PASS,no-set");
  EXPECT_EQ(rows[0].substr(0, rows[0].find(",0,90,")), id + ",cold-90,Table 2,cold,none");
  // The ERROR trial: empty alignment fields.
  EXPECT_EQ(rows[33],
            id + ",warm-faults,Faults,warm,temperature+slope,2,20,0.5,-0.25,20,,,,ERROR,no-set");
  // Shortest round-trip text: it reads back as the stored double.
  const std::string spot = rows[34];
  EXPECT_THAT(spot, HasSubstr(",45.300000000000004,"));
  EXPECT_EQ(std::strtod("45.300000000000004", nullptr), 45.0 + 0.1 + 0.2);
}

TEST_F(StoreReport, MarkdownShowsPaperStyleTables) {
  reports::write_report(reports::build_report(*store_, id_, {.campaign = &plan_}), dir_);
  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("# Campaign report: paper-tables\n"));
  EXPECT_THAT(md, HasSubstr("- Campaign id: " + std::to_string(id_) + "\n"));
  EXPECT_THAT(md, HasSubstr("- State: complete\n"));
  EXPECT_THAT(md, HasSubstr("- Software version: 0.1.0 (commit 0123456789ab)\n"));
  EXPECT_THAT(md, HasSubstr("86400.500 s (24.00 h)"));
  EXPECT_THAT(md, HasSubstr("12.250 s"));

  // Table 2 as the paper prints it: six rows at a fixed point, cold beside warm.
  EXPECT_THAT(md, HasSubstr("### Table: Table 2\n"));
  EXPECT_THAT(md, HasSubstr("Turntable position (outer axis): 90.000 deg."));
  EXPECT_THAT(md, HasSubstr("| Trial | Cold heading (deg) | Cold error (deg) | Warm heading (deg) "
                            "| Warm error (deg) | Cold − warm (deg) |\n"));
  EXPECT_THAT(md, HasSubstr("| 1 | 90.040 | 0.040 | 90.050 | 0.050 | -0.010 |\n"));
  EXPECT_THAT(md, HasSubstr("| 2 | 89.940 | -0.060 | 90.030 | 0.030 | -0.090 |\n"));
  // Differences -0.01 -0.09 0 0.01 0.07 0.1: mean 0.013, sample deviation 0.067.
  EXPECT_THAT(md, HasSubstr("| Mean error | | 0.015 | | 0.002 | 0.013 |\n"));
  // 0.046 as printed; 0.044 where the paper prints 0.043 (see
  // ErrorStatistics.Table2WarmFromPrintedHeadingsIs0_04355).
  EXPECT_THAT(md, HasSubstr("| Precision (1σ) | | 0.046 | | 0.044 | 0.067 |\n"));
  EXPECT_THAT(md, HasSubstr("| Max \\|error\\| | | 0.060 | | 0.050 | 0.100 |\n"));
  EXPECT_THAT(md, HasSubstr("| Verdict (±0.050) | | PASS | | PASS | |\n"));
  // Uncompensated cold starts: the paper's Table 1 offset, which fails the accuracy.
  EXPECT_THAT(md, HasSubstr("| 1 | 90.310 | 0.310 | 90.050 | 0.050 | 0.260 |\n"));
  EXPECT_THAT(md, HasSubstr("| Verdict (±0.050) | | FAIL | | PASS | |\n"));
  // The compensation sets side by side, and what compensation did to the cold-warm shift.
  EXPECT_THAT(md, HasSubstr("| Series | none | temperature+slope |\n"));
  EXPECT_THAT(md, HasSubstr("| cold-90 (cold) | 0.285 ± 0.046 FAIL | 0.015 ± 0.046 PASS |\n"));
  EXPECT_THAT(md, HasSubstr("| Cold − warm mean | 0.283 | 0.013 |\n"));

  // Different lengths leave cells empty; FAIL and ERROR rows are listed with their outcome.
  // A difference needs both rows PASS.
  EXPECT_THAT(md, HasSubstr("| 2 | 19.980 | -0.020 | 20.300 (FAIL) | 0.300 | |\n"));
  EXPECT_THAT(md, HasSubstr("| 3 | | | ERROR | | |\n"));
  EXPECT_THAT(md, HasSubstr("| n (PASS) | | 2 | | 1 | 1 |\n"));
  // A precision of one PASS row, and statistics of none, are left empty.
  EXPECT_THAT(md, HasSubstr("| Precision (1σ) | | 0.021 | | | |\n"));
  EXPECT_THAT(md, HasSubstr("| Mean error | | | | | |\n"));

  // Calibration: stored units and micro-g.
  EXPECT_THAT(md, HasSubstr("## Calibrations\n"));
  EXPECT_THAT(md, HasSubstr("| x | 4.903325e-03 | -1.961330e-05 | 2.941995e-07 | -9.806650e-10 "
                            "| 500 | -2 | 0.03 | -0.0001 | -40.00 to 60.00 | 2.5 | 7 | 1000 |\n"));

  // Events, counted by what interrupted the run, with the message's '|' kept inside its cell.
  EXPECT_THAT(md, HasSubstr("Interruptions: 1 suspended for a device fault, 0 paused by the "
                            "operator, 1 trials repeated for their data, 0 recordings kept as "
                            "interrupted.\n"));
  EXPECT_THAT(md, HasSubstr("| 7200.250 |"));
  EXPECT_THAT(md, HasSubstr("| fault | turntable \\| timeout |\n"));
  EXPECT_THAT(md, Not(HasSubstr("nan")));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The slope calibration's leave-one-out check, and what compensated starts are flagged for.

class SlopeCalibrationReport : public ScratchDir {
 protected:
  static constexpr double ug = 1e-6 * alignment::g0;
  static constexpr double extra_ug = 60.0;  // the odd start's own ramp over 5 minutes
  static constexpr std::size_t odd = 6;     // the second cold start at 20 deg C

  // A unit whose warm-up is k u per axis (u the warm-up left, constants 450 s on, 1300 s off):
  // at 0 and 20 deg C, three cold starts each, a few per cent apart in amplitude (their turn-on
  // scatter), then restarts after 10 s and 20 min off; record `odd_record` has an extra ramp on
  // y of extra_ug per 5 minutes. Bins of 2 s, 400 samples each.
  void store_calibration(std::optional<std::size_t> odd_record) {
    const alignment::ThermalConstants truth{450.0, 1300.0};
    const Eigen::Vector3d k(-130.0 * ug, 100.0 * ug, -200.0 * ug);
    constexpr double spread[] = {0.03, -0.02, 0.0, 0.02, -0.03, 0.01};
    std::size_t record = 0;
    std::size_t cold = 0;
    for (const double ambient : {0.0, 20.0}) {
      std::vector<alignment::PowerHistory> histories(3, {{-14400.0}});
      histories.push_back({{-14400.0, 1800.0, -10.0}});
      histories.push_back({{-14400.0, 1800.0, -1200.0}});
      for (const auto& h : histories) {
        const bool is_cold = h.intervals_s.size() == 1;
        const double gain = 1.0 + (is_cold ? spread[cold++] : 0.0);
        const double u0 = alignment::warmup_left(h, truth).mid();
        std::vector<procedures::CalibrationPoint> points;
        for (double t = 1.0; t < (is_cold ? 1800.0 : 600.0); t += 2.0) {
          procedures::CalibrationPoint p;
          p.record = record;
          p.argument = t;
          p.samples = 400;
          const Eigen::Vector3d b = k * gain * u0 * std::exp(-t / truth.on_tau_s) +
                                    Eigen::Vector3d(5e-6 * record, -2e-5, 1e-5 * ambient);
          for (Eigen::Index a = 0; a < 3; ++a)
            p.bias[a] = b(a);
          if (record == odd_record) p.bias[1] += extra_ug * ug * t / 300.0;
          points.push_back(p);
        }
        procedures::CalibrationRecordInfo info;
        info.power_history = h;
        info.power_on_temp_c = ambient;
        store_->add_calibration_points(id_, 0, record, points, info);
        ++record;
      }
    }
    const auto records = procedures::warmup_records(store_->calibration_points(id_, 0),
                                                    store_->calibration_records(id_, 0));
    const alignment::WarmupFit fit = alignment::fit_warmup(records);
    ASSERT_EQ(fit.status, alignment::Status::ok);
    procedures::CoefficientSet set =
        procedures::slope_coefficient_set(fit.set, "IMU-7", procedures::step_source("slope-cal"));
    set.campaign_id = id_;
    store_->add_coefficients(set);
  }

  void SetUp() override {
    ScratchDir::SetUp();
    store_ = std::make_unique<procedures::Store>(dir_ / "bench.sqlite");
    procedures::CampaignRecord record;
    record.name = "slope";
    record.imu_serial = "IMU-7";
    id_ = store_->create_campaign(
        record, {step(0, "slope-cal", "calibrate-slope", 10), step(1, "cold", "series", 1)});
  }

  // The campaign, finished with a compensated cold start whose indicator is still beyond
  // 3 sigma and whose eq. 16 was not applied.
  reports::CampaignReport build(bool with_site = true) const {
    procedures::TrialRecord trial;
    trial.campaign_id = id_;
    trial.step_index = 1;
    trial.step_name = "cold";
    trial.start = Start::cold;
    procedures::AlignmentRecord a;
    a.compensation = CompensationSet::temperature_slope;
    a.slope_indicator_deg = 0.05;
    a.slope_indicator_sigma_deg = 0.009;
    a.note = alignment::describe(alignment::SlopeUse::ambient_outside);
    a.slope_use = alignment::SlopeUse::ambient_outside;
    trial.alignments = {a};
    store_->add_trial(trial);
    store_->finish_campaign(id_, procedures::CampaignState::complete, "", 3600.0, 1.0);
    reports::ReportSources sources;
    if (with_site) sources.site = alignment::Site{29.5 * alignment::deg, 0.0};
    return reports::build_report(*store_, id_, sources);
  }

  std::unique_ptr<procedures::Store> store_;
  std::int64_t id_ = 0;
};

TEST_F(SlopeCalibrationReport, LeavesEachRecordOutAndJudgesColdStartsByTheirPeersScatter) {
  store_calibration(odd);
  const reports::CampaignReport report = build();
  ASSERT_EQ(report.cross_validations.size(), 1U);
  ASSERT_TRUE(report.cross_validations[0]);
  const reports::CrossValidation& cv = *report.cross_validations[0];
  ASSERT_EQ(cv.rows.size(), 10U);
  // The odd start left out: the others' fit is the warm-up within their few per cent of
  // scatter (3 % of a 50 micro-g ramp), so its own extra ramp is what is left.
  const reports::CrossValidationRow& row = cv.rows[odd];
  EXPECT_EQ(row.record, odd);
  EXPECT_TRUE(row.cold);
  EXPECT_EQ(row.ambient_c, 20.0);
  EXPECT_NEAR(row.ramp_ug[1], extra_ug, 5.0);
  EXPECT_NEAR(row.ramp_ug[0], 0.0, 5.0);  // the levels differ by start, the warm-up does not
  // Level, heading 0: y points north, so eq. 14's ramp term (0.30092 deg per 1e-4 g over
  // 5 minutes: docs/alignment.md) is the heading here and the worst heading.
  EXPECT_NEAR(row.heading_deg, 0.3009 * row.ramp_ug[1] / 100.0, 0.003);
  EXPECT_NEAR(row.worst_heading_deg, std::hypot(row.heading_deg, 0.3009 * row.ramp_ug[0] / 100.0),
              1e-3);
  // Against its peers' few per cent, far beyond its largest z: the calibration fails.
  EXPECT_GT(row.z, row.max_z);
  EXPECT_EQ(row.outcome, Outcome::fail);
  EXPECT_EQ(cv.verdict, Outcome::fail);
  // The restarts are shown, not judged; their warm-up left is what their history gives with the
  // fitted constants (the odd start bends those a little).
  EXPECT_FALSE(cv.rows[3].cold);
  const alignment::ThermalConstants fitted = report.calibrations.at(0).thermal;
  EXPECT_NEAR(
      cv.rows[3].warmup_left,
      1.0 - (1.0 - std::exp(-1800.0 / fitted.on_tau_s)) * std::exp(-10.0 / fitted.off_tau_s),
      1e-5);  // and half what the 4 h soak may have left of an unknown start
  EXPECT_EQ(cv.rows[3].off_s, 10.0);
  EXPECT_TRUE(cv.shared_fitted);
  // The levels' spread about their ambient: 5e-6 m/s^2 per record on x.
  EXPECT_GT(cv.turn_on_sigma_ug[0], 0.1);
}

TEST_F(SlopeCalibrationReport, AHealthyCalibrationPasses) {
  store_calibration(std::nullopt);
  const reports::CampaignReport report = build();
  ASSERT_TRUE(report.cross_validations.at(0));
  const reports::CrossValidation& cv = *report.cross_validations[0];
  for (const auto& row : cv.rows) {
    if (!row.cold) continue;
    EXPECT_LE(row.z, row.max_z) << row.record;
    EXPECT_LT(row.worst_heading_deg, 0.05) << row.record;
  }
  EXPECT_EQ(cv.verdict, Outcome::pass);
  EXPECT_EQ(cv.scatter_dof, 4U);  // six cold starts at two ambients
  // The constants, through the cold starts' few per cent of scatter.
  const alignment::ThermalConstants fitted = report.calibrations.at(0).thermal;
  EXPECT_NEAR(fitted.on_tau_s, 450.0, 0.05 * 450.0);
  EXPECT_NEAR(fitted.off_tau_s, 1300.0, 0.2 * 1300.0);
}

TEST_F(SlopeCalibrationReport, WritesTheCrossValidationAndTheVerdicts) {
  store_calibration(odd);
  const reports::CampaignReport report = build();
  reports::write_report(report, dir_);
  const std::string md = read_text(dir_ / "report.md");
  EXPECT_THAT(md, HasSubstr("Leave-one-out cross-validation"));
  EXPECT_THAT(md, HasSubstr("Shared shape"));
  EXPECT_THAT(md, HasSubstr("Inner thermal state: time constant "));
  EXPECT_THAT(md, HasSubstr("Ambient (the IMU's temperature at power-on): fitted over 0.00 to "
                            "20.00"));
  EXPECT_THAT(md, HasSubstr("| 7 | cold | 20.000 |"));
  EXPECT_THAT(md, HasSubstr("beyond 3σ"));
  EXPECT_THAT(md, HasSubstr("eq. 16 not applied"));
  const nlohmann::json j = nlohmann::json::parse(read_text(dir_ / "report.json"));
  const nlohmann::json& cv = j["calibrations"][0]["cross_validation"];
  ASSERT_EQ(cv["records"].size(), 10U);
  EXPECT_EQ(cv["verdict"], "FAIL");
  EXPECT_EQ(cv["records"][odd]["verdict"], "FAIL");
  EXPECT_EQ(cv["records"][3]["verdict"], nullptr);
  EXPECT_NEAR(cv["records"][odd]["ramp_ug"][1].get<double>(), extra_ug, 5.0);
  EXPECT_EQ(j["calibrations"][0]["thermal_tau_s"]["on"].get<double>(),
            report.calibrations.at(0).thermal.on_tau_s);
  const nlohmann::json& row = j["series"][0]["trials"][0];
  EXPECT_EQ(row["ramp_left"], true);
  EXPECT_EQ(row["slope_indicator_sigma_deg"], 0.009);
  EXPECT_THAT(row["note"].get<std::string>(), HasSubstr("eq. 16 not applied"));
  EXPECT_EQ(row["slope_use"], "ambient-outside");
}

TEST_F(SlopeCalibrationReport, WithoutTheSiteThereIsNoCrossValidation) {
  store_calibration(std::nullopt);
  const reports::CampaignReport report = build(false);
  ASSERT_EQ(report.cross_validations.size(), 1U);
  EXPECT_FALSE(report.cross_validations[0]);
}
