// End-to-end tests of the `bench` tool: each test runs the built executable (BENCH_EXECUTABLE)
// in a fresh directory and checks its exit status, stdout and stderr.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/process.hpp"
#include "tests/store_files.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::HasSubstr;
using testing::StartsWith;

using test_process::RunResult;

/// Runs BENCH_EXECUTABLE with `args` (no shell: each argument is passed as is) and collects
/// its stdout, stderr and exit status.
RunResult run(const std::vector<std::string>& args) {
  std::vector<std::string> argv{BENCH_EXECUTABLE};
  argv.insert(argv.end(), args.begin(), args.end());
  return test_process::run(std::move(argv));
}

/// Number of lines in `text`, each ended by '\n' (a last line without one counts too).
std::size_t line_count(const std::string& text) {
  std::size_t n = 0;
  for (const char c : text)
    n += c == '\n' ? 1 : 0;
  if (!text.empty() && text.back() != '\n') ++n;
  return n;
}

/// a - b wrapped to [-180, 180] [deg], so that 359.9 and 0.1 differ by 0.2.
double angle_difference_deg(double a, double b) {
  return std::remainder(a - b, 360.0);
}

/// The site of every test: the paper's latitude [deg].
constexpr const char* latitude_deg = "29.5";

/// Owns a fresh directory per test under testing::TempDir(), removed afterwards. The pid keeps
/// two builds that run the same test at once (build/dev and build/cli) apart.
class BenchCli : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) /
           ("bench_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path path(const std::string& name) const { return dir_ / name; }

  /// Runs `bench sim-imu ARGS --latitude 29.5 --out FILE` and expects it to succeed.
  void simulate(std::vector<std::string> args, const fs::path& file) const {
    args.insert(args.begin(), "sim-imu");
    args.insert(args.end(), {"--latitude", latitude_deg, "--out", file.string()});
    const RunResult r = run(args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    ASSERT_TRUE(fs::is_regular_file(file));
  }

  /// Runs `bench align --input FILE --latitude 29.5 --json`, expects it to succeed and print
  /// exactly one JSON object on one line, and parses it into `result`.
  static void align_json(const fs::path& file, json& result) {
    const RunResult r =
        run({"align", "--input", file.string(), "--latitude", latitude_deg, "--json"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    ASSERT_EQ(line_count(r.out), 1u) << r.out;
    ASSERT_THAT(r.out, testing::EndsWith("\n"));
    // parse() refuses trailing text, so a second object would fail here too.
    ASSERT_NO_THROW(result = json::parse(r.out)) << r.out;
    ASSERT_TRUE(result.is_object()) << r.out;
    for (const char* key : {"heading_deg", "pitch_deg", "roll_deg", "heading_sigma_deg", "samples",
                            "duration_s", "slope_indicator_deg", "slope_indicator_sigma_deg"}) {
      ASSERT_TRUE(result.contains(key)) << "no key " << key << " in " << r.out;
      ASSERT_TRUE(result[key].is_number()) << key << " is not a number in " << r.out;
    }
  }

  /// Expects a refusal: a non-zero exit, one line on stderr, nothing on stdout.
  static void expect_one_line_refusal(const RunResult& r) {
    EXPECT_NE(r.exit_code, 0);
    EXPECT_EQ(line_count(r.err), 1u) << r.err;
    EXPECT_THAT(r.err, StartsWith("bench: "));
    EXPECT_EQ(r.out, "");
  }

  fs::path dir_;
};

TEST_F(BenchCli, SimImuThenAlignJsonGivesTheTruthNoiseFree) {
  const fs::path file = path("ideal.csv");
  ASSERT_NO_FATAL_FAILURE(simulate(
      {"--heading", "123.4", "--pitch", "2", "--roll", "-3", "--duration", "300", "--noise-free"},
      file));
  json j;
  ASSERT_NO_FATAL_FAILURE(align_json(file, j));

  // An ideal IMU leaves only the rounding of the strapdown and filter arithmetic (about 1e-10
  // deg measured); the CSV round trip is bit-exact. 0.001 deg is far above that and far below
  // the 0.05 deg heading 1-sigma of the real IMU, so any convention or sign slip shows.
  constexpr double attitude_tolerance_deg = 0.001;
  EXPECT_NEAR(angle_difference_deg(j["heading_deg"].get<double>(), 123.4), 0.0,
              attitude_tolerance_deg);
  EXPECT_NEAR(j["pitch_deg"].get<double>(), 2.0, attitude_tolerance_deg);
  EXPECT_NEAR(j["roll_deg"].get<double>(), -3.0, attitude_tolerance_deg);
  // 300 s at the default 200 Hz, all inside the default 300 s window.
  EXPECT_EQ(j["samples"].get<std::size_t>(), 60000u);
}

// The time base is the sample counter, so the window spans exactly samples x period. After
// the default one-hour preheat the stamps start at 3600.005 s, where a double resolves
// ~4.5e-13 s; an interval taken from all 60000 stamps, (t_last - t_first) / 59999, is good to
// ~1e-17 s and the duration to ~1e-12 s, so 1e-9 s leaves a wide margin for arithmetic.
TEST_F(BenchCli, DurationIsTheSampleCountTimesTheIntervalAfterAPreheat) {
  const fs::path file = path("ideal.csv");
  ASSERT_NO_FATAL_FAILURE(
      simulate({"--heading", "123.4", "--duration", "300", "--noise-free"}, file));
  json j;
  ASSERT_NO_FATAL_FAILURE(align_json(file, j));
  EXPECT_NEAR(j["duration_s"].get<double>(), 300.0, 1e-9)
      << "sample_interval_s = " << j.value("sample_interval_s", 0.0);
}

TEST_F(BenchCli, WarmStartWithThePaperImuIsWithinItsSigma) {
  const fs::path file = path("warm.csv");
  ASSERT_NO_FATAL_FAILURE(simulate({"--heading", "90", "--seed", "7"}, file));
  json j;
  ASSERT_NO_FATAL_FAILURE(align_json(file, j));

  // The heading 1-sigma is bounded below by eq. 14's east-drift term, 0.01 deg/h /
  // (15.04 deg/h * cos 29.5 deg) = 0.044 deg, and the filter reports 0.047 deg. Check it lies
  // near that, so that an inflated sigma cannot make the 4-sigma checks below pass vacuously.
  const double heading_sigma_deg = j["heading_sigma_deg"].get<double>();
  EXPECT_GT(heading_sigma_deg, 0.040);
  EXPECT_LT(heading_sigma_deg, 0.060);
  // A warm start leaves constant biases and white noise, which the filter's sigma covers; 4
  // sigma is a 6e-5 two-sided Gaussian tail (seed 7 measured: -0.022 deg, 0.46 sigma).
  const double heading_error_deg = angle_difference_deg(j["heading_deg"].get<double>(), 90.0);
  EXPECT_LT(std::abs(heading_error_deg), 4.0 * heading_sigma_deg);
  // Preheated for an hour, the accelerometers no longer ramp, so the indicator is white noise
  // only, which its sigma (0.009 deg) describes (seed 7 measured: +0.0002 deg).
  EXPECT_LT(std::abs(j["slope_indicator_deg"].get<double>()),
            4.0 * j["slope_indicator_sigma_deg"].get<double>());
}

TEST_F(BenchCli, ColdStartShowsTheSlopeBiasIndicator) {
  const fs::path file = path("cold.csv");
  ASSERT_NO_FATAL_FAILURE(simulate({"--heading", "0", "--seed", "7", "--start", "cold"}, file));
  json j;
  ASSERT_NO_FATAL_FAILURE(align_json(file, j));

  // At heading 0 body y points north, so the y accelerometer's drift after power-on is the
  // north ramp nabla'_N of eq. 14, which moves the fine heading by
  // (nabla'_N / g) / (omega_ie cos L) while the analytic heading over the same window sees
  // only the mean bias; the indicator (fine - analytic) is that term. Over the 300 s window
  // the least-squares slope of the simulated y bias is
  //   warm-up, -1e-4 g with tau 500 s:               -3.31e-7 g/s -> -0.299 deg
  //   self-heating, +0.44 deg C on the y thermal
  //   curve (-8.5 mg over 100 deg C, sinh-shaped):   -0.54e-7 g/s -> -0.048 deg
  // with omega_ie cos 29.5 deg = 6.35e-5 rad/s: -0.35 deg expected, negative because the bias
  // falls. Seed 7 measured -0.332 deg, against a 1-sigma of 0.009 deg. -0.15 deg is half the
  // warm-up term alone, and 16 sigma away from a warm start's zero.
  EXPECT_LT(j["slope_indicator_deg"].get<double>(), -0.15);
  EXPECT_GT(std::abs(j["slope_indicator_deg"].get<double>()),
            3.0 * j["slope_indicator_sigma_deg"].get<double>());
}

// The third kind of start: a warm IMU switched off and aligned at once from power-on. After 10 s
// off it keeps 1.65 % of a cold start's warm-up (docs/imu-model.md): its indicator is white
// noise as a warm start's is; after 4 h off it is a cold start, and its indicator says ramp.
TEST_F(BenchCli, RestartStartsAreWarmAfterTenSecondsAndColdAfterASoak) {
  const auto indicator = [this](const std::string& off, const std::string& name) {
    const fs::path file = path(name);
    simulate({"--heading", "0", "--seed", "7", "--start", "restart", "--off", off}, file);
    json j;
    align_json(file, j);
    return std::pair{j["slope_indicator_deg"].get<double>(),
                     j["slope_indicator_sigma_deg"].get<double>()};
  };
  // 1.65 % of the -0.35 deg ramp term is 0.006 deg, under one sigma of 0.009 deg: 4 sigma.
  const auto [quick, quick_sigma] = indicator("10", "restart-10s.csv");
  EXPECT_LT(std::abs(quick), 4.0 * quick_sigma);
  // The cold start's ramp term, as in ColdStartShowsTheSlopeBiasIndicator.
  const auto [soaked, soaked_sigma] = indicator("14400", "restart-4h.csv");
  EXPECT_LT(soaked, -0.15);
  EXPECT_GT(std::abs(soaked), 3.0 * soaked_sigma);
}

TEST_F(BenchCli, TextOutputNamesHeadingPitchRoll) {
  const fs::path file = path("ideal.csv");
  ASSERT_NO_FATAL_FAILURE(simulate({"--heading", "45", "--noise-free"}, file));
  const RunResult r = run({"align", "--input", file.string(), "--latitude", latitude_deg});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  std::vector<std::string> lines;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);)
    lines.push_back(line);
  ASSERT_GE(lines.size(), 3u) << r.out;
  EXPECT_THAT(lines[0], StartsWith("heading"));
  EXPECT_THAT(lines[1], StartsWith("pitch"));
  EXPECT_THAT(lines[2], StartsWith("roll"));
  EXPECT_THAT(lines[0], HasSubstr("45.0000 deg"));
}

TEST_F(BenchCli, RefusesAMissingFileNamingIt) {
  const fs::path file = path("no_such_recording.csv");
  const RunResult r = run({"align", "--input", file.string(), "--latitude", latitude_deg});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(file.string()));
  EXPECT_THAT(r.err, HasSubstr("cannot be read: No such file or directory"));
}

// A config-like file is a regular file of at most 1 MiB: a FIFO (which would hold the command
// until something writes to it), a device or an oversized file is refused at once, named.
TEST_F(BenchCli, RunRefusesWhatIsNoRegularFileAtOnce) {
  const fs::path fifo = path("bench.yaml");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  test_text::write_text(path("campaign.yaml"), "name: x\nsteps: []\n");
  test_text::write_text(path("big.yaml"), std::string((1 << 20) + 1, '#'));
  const auto refusal = [&](const fs::path& bench) {
    const RunResult r =
        run({"run", path("campaign.yaml").string(), "--bench", bench.string(), "--dry-run"});
    expect_one_line_refusal(r);
    EXPECT_THAT(r.err, HasSubstr(bench.string() + ": is "));
    return r.err;
  };
  EXPECT_THAT(refusal(fifo), HasSubstr("a FIFO (named pipe), not a file"));
  EXPECT_THAT(refusal("/dev/zero"), HasSubstr("a character device, not a file"));
  EXPECT_THAT(refusal(path("big.yaml")), HasSubstr("over the limit of 1048576 bytes"));
}

TEST_F(BenchCli, RefusesABadRecordingNamingTheLine) {
  // The header is line 1, so data row 3 is line 4.
  const fs::path file = path("bad.csv");
  {
    std::ofstream out(file, std::ios::binary);
    out << "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps,temp_c\n"
           "0.005,0,0,0,0,0,0.049,20\n"
           "0.010,0,0,0,0,0,0.049,20\n"
           "0.015,0,0,0,0,1.5x,0.049,20\n"
           "0.020,0,0,0,0,0,0.049,20\n";
  }
  const RunResult r = run({"align", "--input", file.string(), "--latitude", latitude_deg});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(file.string() + ":line 4: "));
  EXPECT_THAT(r.err, HasSubstr("'1.5x' in column dv_y_mps is not a number"));
}

TEST_F(BenchCli, RefusesARecordingShorterThanTheWindow) {
  const fs::path file = path("short.csv");
  ASSERT_NO_FATAL_FAILURE(simulate({"--heading", "0", "--duration", "60"}, file));
  const RunResult r = run({"align", "--input", file.string(), "--latitude", latitude_deg});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(file.string()));
  EXPECT_THAT(r.err, HasSubstr("window"));
}

TEST_F(BenchCli, RefusesBadOptions) {
  const fs::path file = path("never.csv");
  const std::vector<std::vector<std::string>> bad = {
      {"sim-imu", "--heading", "0", "--latitude", latitude_deg, "--start", "lukewarm", "--out",
       file.string()},
      {"sim-imu", "--heading", "0", "--latitude", "95", "--out", file.string()},
      {"sim-imu", "--heading", "0", "--latitude", latitude_deg},
  };
  for (const auto& args : bad) {
    SCOPED_TRACE(testing::PrintToString(args));
    const RunResult r = run(args);
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err, "");
    EXPECT_EQ(r.out, "");
    // Nothing written: neither the recording nor a stale temporary file.
    EXPECT_TRUE(fs::is_empty(dir_));
  }
}

// Both programs print the CMake project's version and the source commit (docs/install.md,
// "Versions"), the same, and nothing else; --version needs none of benchd's required options.
TEST_F(BenchCli, BenchAndBenchdPrintTheProjectVersionAndTheCommit) {
  const RunResult bench = run({"--version"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  EXPECT_THAT(bench.out, testing::MatchesRegex("bench " BENCH_PROJECT_VERSION
                                               " \\(commit ([0-9a-f]{12}(-dirty)?|unknown)\\)\n"));
  EXPECT_EQ(bench.err, "");
  const RunResult benchd = test_process::run({BENCHD_EXECUTABLE, "--version"});
  ASSERT_EQ(benchd.exit_code, 0) << benchd.err;
  EXPECT_EQ(benchd.out, "benchd " + bench.out.substr(std::string("bench ").size()));
}

TEST_F(BenchCli, HelpWorksOnEveryCommand) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--help"}, "sim-imu"},
      {{"sim-imu", "--help"}, "--heading"},
      {{"align", "--help"}, "--input"},
      {{"allan", "--help"}, "--tau"},
  };
  for (const auto& [args, option] : cases) {
    SCOPED_TRACE(testing::PrintToString(args));
    const RunResult r = run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("Usage:"));
    EXPECT_THAT(r.out, HasSubstr(option));
  }
}

}  // namespace

namespace {

TEST_F(BenchCli, CanLogsOfBothFramingsAlignLikeTheCsvOfTheSameRun) {
  const std::vector<std::string> run_args{"--heading", "211.5", "--start", "cold", "--seed", "4"};
  simulate(run_args, path("run.csv"));
  simulate(run_args, path("run.log"));
  auto fd_args = run_args;
  fd_args.push_back("--fd");
  simulate(fd_args, path("run_fd.log"));
  json csv;
  json classic;
  json fd;
  align_json(path("run.csv"), csv);
  align_json(path("run.log"), classic);
  align_json(path("run_fd.log"), fd);
  // The logs differ from the CSV only by the protocol's quantisation (2e-10 rad, 4e-9 m/s per
  // sample, rounding carried), worth ~1e-8 rad of heading; 1e-6 deg leaves a wide margin.
  EXPECT_NEAR(classic["heading_deg"].get<double>(), csv["heading_deg"].get<double>(), 1e-6);
  EXPECT_NEAR(fd["heading_deg"].get<double>(), csv["heading_deg"].get<double>(), 1e-6);
  EXPECT_EQ(classic["samples"], csv["samples"]);
}

TEST_F(BenchCli, RefusesALogWithLostSamplesNamingTheLoss) {
  simulate({"--heading", "10", "--duration", "310"}, path("run.log"));
  // Drop the four frames of one sample in the middle: a gap the alignment must not see through.
  std::ifstream in(path("run.log"));
  std::ofstream out(path("gap.log"));
  std::string line;
  for (int n = 0; std::getline(in, line); ++n) {
    if (n < 40000 || n >= 40004) out << line << '\n';
  }
  out.close();
  const RunResult r =
      run({"align", "--input", path("gap.log").string(), "--latitude", latitude_deg});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr("gap.log"));
  EXPECT_THAT(r.err, HasSubstr("1 of 62000 samples lost"));
}

}  // namespace

namespace {

TEST_F(BenchCli, ReportTabulatesAResultsCsvIntoReportBesideIt) {
  std::ofstream(path("table.csv")) << "series,start,position_deg,heading_deg\n"
                                      "circle,cold,0,359.96\n"
                                      "circle,cold,60,60.02\n";
  const RunResult r = run({"report", "--results", path("table.csv").string(), "--format", "md"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  // --format md writes report.md only, into DIR/report by default, and prints its path.
  EXPECT_EQ(r.out, (path("report") / "report.md").string() + "\n");
  EXPECT_TRUE(fs::is_regular_file(path("report") / "report.md"));
  EXPECT_FALSE(fs::exists(path("report") / "report.csv"));
}

TEST_F(BenchCli, ReportWritesTheHtmlPageAndItsFigures) {
  std::ofstream(path("table.csv")) << "series,start,position_deg,heading_deg\n"
                                      "circle,cold,0,359.96\n"
                                      "circle,cold,60,60.02\n";
  const RunResult r = run({"report", "--results", path("table.csv").string(), "--format", "html",
                           "--accuracy", "0.01"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The page, then its one figure (the heading errors of the one table).
  const fs::path dir = path("report");
  EXPECT_EQ(r.out, (dir / "report.html").string() + "\n" +
                       (dir / "figures" / "heading-error-circle.svg").string() + "\n");
  const std::string html = test_text::read_text(dir / "report.html");
  EXPECT_THAT(html, HasSubstr("<figure id=\"heading-error-circle\">"));
  // Errors -0.04 and 0.02: the mean is within 0.01 deg, the spread is not.
  EXPECT_THAT(html, HasSubstr("Verdict (±0.010)"));
  EXPECT_THAT(html, HasSubstr("FAIL"));
  EXPECT_FALSE(fs::exists(dir / "report.md"));
}

TEST_F(BenchCli, ReportRefusesBadSourcesInOneLine) {
  std::ofstream(path("bad.csv")) << "series,start,position_deg,heading_deg\ncircle,cold,0,north\n";
  const std::string csv = path("bad.csv").string();
  const std::vector<std::vector<std::string>> bad = {
      {"report"},                                       // no source
      {"report", "--results", csv, "--campaign", "1"},  // two sources
      {"report", "--campaign", "1"},                    // --campaign without --store
      {"report", "--campaign", "1", "--store", path("none.sqlite").string()},  // no such store
      {"report", "--results", csv, "--format", "pdf"},                         // unknown format
      {"report", "--results", csv, "--samples"},         // no recordings to export
      {"report", "--results", csv, "--accuracy", "-1"},  // an accuracy out of range
      {"report", "--results", csv, "--bench", csv},      // a bench without a campaign
  };
  for (const auto& args : bad) {
    SCOPED_TRACE(testing::PrintToString(args));
    const RunResult r = run(args);
    expect_one_line_refusal(r);
    EXPECT_EQ(r.exit_code, 2);
  }
  const RunResult r = run({"report", "--results", csv});
  expect_one_line_refusal(r);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err,
              HasSubstr(csv + ":line 2, column heading_deg: 'north' is not a finite number"));
  EXPECT_FALSE(fs::exists(path("report")));
}

// The daemon's commands without a daemon: one line naming the socket, for every call.
TEST_F(BenchCli, DaemonCommandsWithoutADaemonSayWhereTheyLooked) {
  const std::string socket = path("no-daemon.sock").string();
  for (const std::vector<std::string>& call : {std::vector<std::string>{"list"},
                                               {"status"},
                                               {"pause"},
                                               {"resume"},
                                               {"abort"},
                                               {"cancel", "1"},
                                               {"results", "1"}}) {
    std::vector<std::string> args = call;
    args.insert(args.end(), {"--socket", socket});
    const RunResult r = run(args);
    expect_one_line_refusal(r);
    EXPECT_THAT(r.err, HasSubstr("no benchd at " + socket)) << call[0];
  }
  const RunResult missing = run({"submit", path("none.yaml").string(), "--socket", socket});
  expect_one_line_refusal(missing);
  EXPECT_THAT(missing.err, HasSubstr("none.yaml"));
}

}  // namespace

namespace {

// `bench allan` on 20 minutes of the simulated IMU's CAN log at 50 Hz (warm: its noise only).
// The random walks are read at tau = 1 s on a line whose best point has 60000 clusters (0.3 %):
// 10 % of the simulator's 0.001 deg/sqrt(h) and 10 micro-g/sqrt(Hz) catches a unit or factor
// slip. Twenty minutes cannot show the floor of either triad (docs/characterisation.md): the
// gyros' bias instability must be flagged, not printed.
TEST_F(BenchCli, AllanReadsTheSimulatorsRandomWalksAndFlagsWhatItCannotRead) {
  const fs::path file = path("static.log");
  ASSERT_NO_FATAL_FAILURE(
      simulate({"--heading", "30", "--duration", "1200", "--rate", "50", "--seed", "3"}, file));
  const RunResult r =
      run({"allan", "--input", file.string(), "--rate", "50", "--latitude", latitude_deg,
           "--attitude", "30", "0", "0", "--tau", "1", "--tau", "100", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  ASSERT_EQ(line_count(r.out), 1u) << r.out;
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << r.out;
  EXPECT_EQ(j["samples"].get<std::size_t>(), 60000u);
  EXPECT_EQ(j["rate_hz"].get<double>(), 50.0);
  ASSERT_EQ(j["gyro"]["terms"].size(), 3u);
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const json& arw = j["gyro"]["terms"][a]["arw_deg_per_sqrt_h"];
    const json& vrw = j["accel"]["terms"][a]["vrw_ug_per_sqrt_hz"];
    ASSERT_TRUE(arw["found"].get<bool>()) << arw;
    ASSERT_TRUE(vrw["found"].get<bool>()) << vrw;
    EXPECT_NEAR(arw["value"].get<double>(), 0.001, 0.0001);
    EXPECT_NEAR(vrw["value"].get<double>(), 10.0, 1.0);
    EXPECT_EQ(arw["tau_s"].get<double>(), 1.0);
    const json& instability = j["gyro"]["terms"][a]["bias_instability_dph"];
    EXPECT_FALSE(instability["found"].get<bool>());
    EXPECT_TRUE(instability["value"].is_null());
    EXPECT_THAT(instability["note"].get<std::string>(), HasSubstr("still falls"));
    // The biases against the Earth rate and gravity at the attitude: the simulator's turn-on
    // drift (0.0045 deg/h 1-sigma) and accelerometer bias (20 micro-g) plus its scale factors
    // on g (up to 60 ppm): far inside these bounds, while a missing Earth rate (15 deg/h) or
    // gravity would be far outside.
    EXPECT_LT(std::abs(j["gyro"]["bias_dph"][a].get<double>()), 0.05);
    EXPECT_LT(std::abs(j["accel"]["bias_ug"][a].get<double>()), 200.0);
  }
  EXPECT_EQ(j["in_run_means"].get<std::size_t>(), 12u);
  const auto warnings = j["warnings"].get<std::vector<std::string>>();
  EXPECT_THAT(warnings, testing::Contains(HasSubstr("gyro x: bias instability not found")));

  // The text form: the tables, the terms in their units, and the warnings.
  const RunResult text =
      run({"allan", "--input", file.string(), "--rate", "50", "--latitude", latitude_deg});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("gyro Allan deviation [deg/h]"));
  EXPECT_THAT(text.out, HasSubstr("ARW [deg/sqrt(h)]"));
  EXPECT_THAT(text.out, HasSubstr("VRW [micro-g/sqrt(Hz)]"));
  EXPECT_THAT(text.out, HasSubstr("biases: not given without --attitude"));
  EXPECT_THAT(text.out, HasSubstr("warning: gyro x: bias instability not found"));
}

// A cluster time the record cannot resolve is an error naming the file and the tau.
TEST_F(BenchCli, AllanRefusesARecordTooShortForATau) {
  const fs::path file = path("short.csv");
  ASSERT_NO_FATAL_FAILURE(simulate({"--heading", "0", "--duration", "600", "--rate", "20"}, file));
  // The CSV's rate is its time stamps' (20 Hz), whatever --rate says.
  const RunResult r = run({"allan", "--input", file.string(), "--latitude", latitude_deg, "--tau",
                           "10", "--tau", "100"});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(file.string()));
  EXPECT_THAT(r.err, HasSubstr("cannot resolve the cluster time 100 s (--tau)"));
  // Neither a site nor a bench config: refused before reading anything.
  const RunResult no_site = run({"allan", "--input", file.string()});
  expect_one_line_refusal(no_site);
  EXPECT_THAT(no_site.err, HasSubstr("--latitude (or --bench) is required"));
}

// One runner at a time owns a store: `bench run --out DATA_DIR` into the data folder of a benchd
// that runs a campaign there is refused in one line naming benchd, instead of resuming benchd's
// campaign beside it; benchd's campaign goes on, and ends as the operator ends it (aborted),
// not in error.
TEST_F(BenchCli, RunIntoTheStoreOfARunningBenchdIsRefusedNamingIt) {
  const fs::path campaign = path("hold.yaml");
  test_text::write_text(campaign,
                        "name: hold\nsteps:\n  - {kind: soak, name: hold, wait_stable: false, "
                        "duration_s: 36000}\n");
  const fs::path config = path("benchd.yaml");
  // Real time (time_scale 1): the soak lasts ten hours unless aborted.
  test_text::write_text(config, "bench: " + std::string(BENCH_SOURCE_DIR) +
                                    "/configs/bench.sim.yaml\ndata_dir: " + path("data").string() +
                                    "\ntime_scale: 1\n");
  // Its log goes to DATA_DIR/benchd.log; standard error is dropped so that no pipe fills.
  test_process::Child benchd({"/bin/sh", "-c", "exec \"$0\" --config \"$1\" 2>/dev/null",
                              BENCHD_EXECUTABLE, config.string()});
  const std::optional<std::string> socket_line = benchd.read_line(std::chrono::seconds(30));
  ASSERT_TRUE(socket_line) << "benchd printed no socket line";
  ASSERT_THAT(*socket_line, StartsWith("socket "));
  const std::string socket = socket_line->substr(7);
  ASSERT_EQ(run({"submit", "--socket", socket, campaign.string()}).exit_code, 0);
  // Until its runner holds the store (the campaign is stored, the soak running).
  bool running = false;
  for (int i = 0; i < 600 && !running; ++i) {
    const RunResult status = run({"status", "--socket", socket, "--json"});
    running = status.exit_code == 0 && json::parse(status.out).value("state", "") == "running";
    if (!running) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(running) << "benchd's campaign never ran";

  // The same campaign file and bench config: without the lock this would resume benchd's run.
  const RunResult second = run({"run", campaign.string(), "--bench",
                                std::string(BENCH_SOURCE_DIR) + "/configs/bench.sim.yaml", "--out",
                                path("data").string()});
  expect_one_line_refusal(second);
  EXPECT_EQ(second.exit_code, 1);
  EXPECT_THAT(second.err, HasSubstr((path("data") / "bench.sqlite").string() +
                                    ": the store is in use by another campaign runner (pid " +
                                    std::to_string(benchd.pid()) + " (benchd) since "));
  const fs::path store = path("data") / "bench.sqlite";
  EXPECT_EQ(test_store::sql_text(store, "SELECT count(*) FROM campaigns"), "1");
  EXPECT_EQ(test_store::sql_text(store, "SELECT state FROM campaigns"), "running");

  ASSERT_EQ(run({"abort", "--socket", socket}).exit_code, 0);
  std::string state;
  for (int i = 0; i < 600 && state != "aborted"; ++i) {
    state = test_store::sql_text(store, "SELECT state FROM campaigns");
    if (state != "aborted") std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(state, "aborted");
}

// A recording is read from a regular file only, and line by line: a FIFO (which would hold the
// command until something writes to it), a device behind a recording's name (/dev/zero is
// endless), a directory, or a file of NUL bytes without a line end is refused at once, named,
// by `bench allan` and `bench align`, in both formats.
TEST_F(BenchCli, AllanAndAlignRefuseWhatIsNoRegularFileAtOnce) {
  std::vector<std::pair<fs::path, std::string>> inputs;
  for (const char* ext : {".log", ".csv"}) {
    const fs::path fifo = path(std::string("fifo") + ext);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    inputs.emplace_back(fifo, ": is a FIFO (named pipe), not a file");
    const fs::path zero = path(std::string("zero") + ext);
    fs::create_symlink("/dev/zero", zero);
    inputs.emplace_back(zero, ": is a character device, not a file");
    const fs::path dir = path(std::string("dir") + ext);
    fs::create_directory(dir);
    inputs.emplace_back(dir, ": is a directory, not a file");
    // What /dev/zero would give, as a file: refused on its first line, not read to its end.
    const fs::path nul = path(std::string("nul") + ext);
    test_text::write_text(nul, std::string(std::size_t{1} << 20, '\0'));
    inputs.emplace_back(nul, ":line 1: a NUL byte at byte offset 0");
  }
  for (const char* command : {"allan", "align"}) {
    for (const auto& [input, reason] : inputs) {
      SCOPED_TRACE(std::string(command) + " " + input.string());
      const auto start = std::chrono::steady_clock::now();
      const RunResult r = run({command, "--input", input.string(), "--latitude", latitude_deg});
      // A blocked open or an endless read would never end: any answer within a minute is one
      // the command gave by itself (it gives this one in well under a second).
      EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(60));
      expect_one_line_refusal(r);
      EXPECT_THAT(r.err, HasSubstr(input.string() + reason));
    }
  }
}

// The commands that only read a store (report, realign, coefficients export) open it read-only:
// an older one is refused, naming --migrate, and left byte for byte as it was; with --migrate
// it is migrated in place, and the command says so.
TEST_F(BenchCli, ReadersRefuseAnOlderStoreUnchangedUnlessAskedToMigrate) {
  fs::create_directories(path("run"));
  const fs::path store = path("run/bench.sqlite");
  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "tests/procedures/fixtures/store-v4.sqlite", store);
  const std::string before = test_text::read_text(store);
  const std::string golden = std::string(BENCH_SOURCE_DIR) + "/tests/golden/coefficients.json";
  const std::vector<std::vector<std::string>> readers{
      {"report", "--campaign", "1", "--store", store.string(), "--out", path("r").string()},
      {"realign", "--campaign", "1", "--store", store.string(), "--coefficients", golden, "--out",
       path("a").string()},
      {"coefficients", "export", "--store", store.string(), "--serial", "SIM-0001", "--out",
       path("c.yaml").string()}};
  for (const std::vector<std::string>& args : readers) {
    SCOPED_TRACE(args[0]);
    const RunResult r = run(args);
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err, testing::StartsWith("bench: " + store.string() +
                                           ": store schema version 4 is older than this build's "
                                           "version "));
    EXPECT_THAT(r.err, testing::EndsWith(", and a read-only open does not migrate it: add "
                                         "--migrate to migrate it in place (then older builds "
                                         "cannot open it)\n"));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
    EXPECT_TRUE(test_text::read_text(store) == before) << "the store changed";
  }
  EXPECT_EQ(test_store::sql_text(store, "PRAGMA user_version"), "4");

  const RunResult r = run({"coefficients", "export", "--store", store.string(), "--serial",
                           "SIM-0001", "--out", path("c.yaml").string(), "--migrate"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, testing::StartsWith("bench: " + store.string() +
                                         ": store migrated from schema version 4 to "));
  EXPECT_NE(test_store::sql_text(store, "PRAGMA user_version"), "4");
}

// A store written before the runs kept what a report needs still reports, and says what it
// lacks instead of showing another bench's figures as its own.
TEST_F(BenchCli, AnOlderStoreStillReportsAndSaysWhatItLacks) {
  fs::create_directories(path("run"));
  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "tests/procedures/fixtures/store-v4.sqlite",
                path("run/bench.sqlite"));
  const fs::path out = path("old");
  const RunResult r =
      run({"report", "--campaign", "1", "--store", path("run/bench.sqlite").string(), "--bench",
           std::string(BENCH_SOURCE_DIR) + "/configs/bench.sim.yaml", "--out", out.string(),
           "--migrate"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string md = test_text::read_text(out / "report.md");
  EXPECT_THAT(md, HasSubstr("it lacks:"));
  EXPECT_THAT(md, HasSubstr("the IMU's framing and rate: taken from the bench config now"));
  EXPECT_THAT(md, HasSubstr("a series' table is its step's name"));
  EXPECT_THAT(md, HasSubstr("the recordings of 2 cold starts (first: c1-cold-001-a1.log)"));
  EXPECT_THAT(md, HasSubstr("### Table: cold"));
  // Version 4 recorded no software version.
  EXPECT_THAT(md, HasSubstr("- Software version: unknown (not recorded: stores before schema "
                            "version 6 have none)\n"));
  const json report = json::parse(test_text::read_text(out / "report.json"));
  EXPECT_FALSE(report["missing"].empty());
  EXPECT_TRUE(report["campaign"]["software_version"].is_null());
}

}  // namespace
