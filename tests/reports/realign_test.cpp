// `bench realign` end to end: the golden campaign (tests/golden) run once by the real `bench` on
// the simulated bench, then re-aligned by the real `bench` with its own and with other
// coefficients, from a copy of the run per test.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "alignment/units.hpp"
#include "tests/process.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using testing::HasSubstr;
using testing::StartsWith;

const fs::path source_dir = BENCH_SOURCE_DIR;
const fs::path golden_coefficients = source_dir / "tests/golden/coefficients.json";

test_process::RunResult bench(std::vector<std::string> args) {
  args.insert(args.begin(), BENCH_EXECUTABLE);
  return test_process::run(std::move(args));
}

/// One report.csv row of `bench realign`, by column name.
using Row = std::map<std::string, std::string>;

std::vector<Row> read_csv(const fs::path& file) {
  std::istringstream in(test_text::read_text(file));
  std::string line;
  std::vector<std::string> header;
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream cells(line);
    // The golden campaign's names hold no comma or quote: no field is quoted.
    for (std::string cell; std::getline(cells, cell, ',');)
      fields.push_back(cell);
    if (header.empty()) {
      header = fields;
      continue;
    }
    Row row;
    for (std::size_t i = 0; i < header.size() && i < fields.size(); ++i)
      row[header[i]] = fields[i];
    rows.push_back(row);
  }
  return rows;
}

/// The golden campaign run once for the suite; each test works on its own copy of the run.
class BenchRealign : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    run_dir_ = fs::path(testing::TempDir()) / ("bench_realign_run_" + std::to_string(::getpid()));
    fs::remove_all(run_dir_);
    // The campaign runs on a copy of the simulated bench's config and profiles, removed once it
    // has run: realign reads the bench a campaign ran on from the store, never from its file.
    const fs::path bench_dir =
        fs::path(testing::TempDir()) / ("bench_realign_bench_" + std::to_string(::getpid()));
    fs::remove_all(bench_dir);
    fs::create_directories(bench_dir);
    fs::copy_file(source_dir / "configs/bench.sim.yaml", bench_dir / "bench.sim.yaml");
    fs::copy(source_dir / "configs/devices", bench_dir / "devices", fs::copy_options::recursive);
    bench_file_ = bench_dir / "bench.sim.yaml";
    const auto r = bench({"run", (source_dir / "tests/golden/campaign.yaml").string(), "--bench",
                          bench_file_.string(), "--out", run_dir_.string()});
    fs::remove_all(bench_dir);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { fs::remove_all(run_dir_); }

  void SetUp() override {
    ASSERT_TRUE(fs::exists(run_dir_ / "bench.sqlite")) << "the golden campaign did not run";
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) /
           ("bench_realign_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::copy(run_dir_, dir_, fs::copy_options::recursive);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path store() const { return dir_ / "bench.sqlite"; }

  /// Runs `bench realign` on this test's copy with `coefficients`.
  test_process::RunResult realign(const fs::path& coefficients,
                                  std::vector<std::string> more = {}) const {
    std::vector<std::string> args{
        "realign",        "--campaign",         "1", "--store", store().string(),
        "--coefficients", coefficients.string()};
    args.insert(args.end(), more.begin(), more.end());
    return bench(args);
  }

  /// The golden coefficients with `delta_mps2` added to k0 of the temperature set's `axis`.
  fs::path shifted_coefficients(std::size_t axis, double delta_mps2) const {
    auto file = nlohmann::json::parse(test_text::read_text(golden_coefficients));
    for (auto& set : file["sets"]) {
      if (set["kind"] == "temperature")
        set["axes"][axis]["k"][0] = set["axes"][axis]["k"][0].get<double>() + delta_mps2;
    }
    const fs::path out = dir_ / "shifted.json";
    test_text::write_text(out, file.dump(2));
    return out;
  }

  /// Expects a refusal: exit 2 (bad input), one line on stderr, nothing on stdout.
  static void expect_one_line_refusal(const test_process::RunResult& r) {
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, StartsWith("bench: "));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.out, "");
  }

  static inline fs::path run_dir_;
  static inline fs::path bench_file_;  ///< the bench config the campaign ran on, removed since
  fs::path dir_;
};

TEST_F(BenchRealign, WithTheCampaignsOwnCoefficientsEveryAlignmentComesBackBitForBit) {
  // The campaign ran with these coefficients (its `coefficients:` file): the same recordings
  // through the runner's own compensation and alignment give the stored values exactly, with
  // the bench config read from the store (its file is gone).
  ASSERT_FALSE(fs::exists(bench_file_));
  const auto r = realign(golden_coefficients);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path out = dir_ / "realign-1-coefficients";
  EXPECT_THAT(r.out, HasSubstr((out / "report.md").string()));
  EXPECT_THAT(r.out, HasSubstr("5 trials of campaign 1 re-aligned"));
  const std::vector<Row> rows = read_csv(out / "report.csv");
  // 1 align trial x 2 sets + 4 series trials x 3 sets.
  ASSERT_EQ(rows.size(), 14u);
  for (const Row& row : rows) {
    SCOPED_TRACE(row.at("series") + " " + row.at("compensation") + " " + row.at("trial"));
    EXPECT_EQ(row.at("heading_deg"), row.at("stored_heading_deg"));
    EXPECT_EQ(row.at("error_deg"), row.at("stored_error_deg"));
    EXPECT_EQ(row.at("outcome"), "PASS");
    EXPECT_EQ(row.at("stored_outcome"), "PASS");
  }
  const std::string md = test_text::read_text(out / "report.md");
  EXPECT_THAT(md, HasSubstr("| cold | golden | cold | temperature+slope | 0.045 ± 0.003 PASS (n 2) "
                            "| 0.045 ± 0.003 PASS (n 2) | 0.000 |"));
}

TEST_F(BenchRealign, AnAccelerometerBiasMovesTheCompensatedHeadingsByEq14) {
  // 1e-3 m/s^2 (0.1 mg) more on x's k0: eq. 15 then takes that much more off x, whose east
  // component at a level heading psi is cos(psi) (x at 30 and 210 deg), and eq. 14's
  // phi_U = (nabla_E / g) tan L moves the heading by delta cos(psi) tan L / g [rad]: 2.86e-3 deg
  // at this latitude, with opposite signs at 30 and 210 deg. The relation is first order in
  // delta / g (1e-4); the 120 s window leaves the fine alignment a little short of its steady
  // state (up to 2 % here), and g0 stands for the local gravity (0.1 %): 5 % covers both.
  const double delta_mps2 = 1e-3;
  const auto r = realign(shifted_coefficients(0, delta_mps2));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double latitude_rad = 29.5 * alignment::deg;  // configs/bench.sim.yaml
  std::size_t compensated = 0;
  for (const Row& row : read_csv(dir_ / "realign-1-shifted" / "report.csv")) {
    SCOPED_TRACE(row.at("series") + " " + row.at("compensation") + " " + row.at("trial"));
    const double moved = std::stod(row.at("heading_deg")) - std::stod(row.at("stored_heading_deg"));
    if (row.at("compensation") == "none") {
      EXPECT_EQ(row.at("heading_deg"), row.at("stored_heading_deg"));  // no coefficient applied
      continue;
    }
    if (row.at("series") == "align-45") continue;  // tilted: its east component is not cos(psi)
    const double psi = std::stod(row.at("truth_heading_deg")) * alignment::deg;
    const double eq14_deg =
        -delta_mps2 * std::cos(psi) * std::tan(latitude_rad) / alignment::g0 / alignment::deg;
    EXPECT_NEAR(moved, eq14_deg, 0.05 * std::abs(eq14_deg));
    ++compensated;
  }
  EXPECT_EQ(compensated, 8u);  // cold and warm, 2 trials, temperature and temperature+slope
}

/// Every path under `dir`, sorted.
std::vector<fs::path> listing(const fs::path& dir) {
  std::vector<fs::path> paths;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    paths.push_back(entry.path());
  std::sort(paths.begin(), paths.end());
  return paths;
}

TEST_F(BenchRealign, ChangesNothingStored) {
  const fs::path coefficients = shifted_coefficients(1, 2e-3);
  const std::string before = test_text::read_text(store());
  ASSERT_FALSE(before.empty());
  const std::vector<fs::path> files = listing(dir_);
  const fs::path out = dir_.string() + "-out";
  const auto r = realign(coefficients, {"--out", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test_text::read_text(store()), before);
  // Nothing beside the store either (no journal or WAL left behind): the report went to --out.
  EXPECT_EQ(listing(dir_), files);
  EXPECT_TRUE(fs::is_regular_file(out / "report.md"));
  EXPECT_TRUE(fs::is_regular_file(out / "report.csv"));
  fs::remove_all(out);
}

TEST_F(BenchRealign, RefusesABadCoefficientsFileNamingIt) {
  const fs::path bad = dir_ / "bad.json";
  test_text::write_text(bad, R"({"format": "bench-coefficients", "version": 2, "sets": [{}]})");
  auto r = realign(bad);
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(bad.string() + ":1:sets[0].imu_serial: missing key"));

  // Well formed, but for another IMU: nothing to re-align with.
  const fs::path other = dir_ / "other.json";
  std::string text = test_text::read_text(golden_coefficients);
  for (std::size_t at = text.find("SIM-0001"); at != std::string::npos;
       at = text.find("SIM-0001", at)) {
    text.replace(at, 8, "SIM-0002");
  }
  test_text::write_text(other, text);
  r = realign(other);
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(other.string() + ": holds no coefficient set of IMU SIM-0001"));
  EXPECT_FALSE(fs::exists(dir_ / "realign-1-other"));
}

TEST_F(BenchRealign, RefusesAnUnknownCampaignNamingTheStore) {
  const auto r = bench({"realign", "--campaign", "7", "--store", store().string(), "--coefficients",
                        golden_coefficients.string()});
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(store().string() + ": holds no campaign 7"));
}

TEST_F(BenchRealign, RefusesAMissingRecordingNamingItAndWritesNothing) {
  const fs::path gone = dir_ / "recordings" / "c1-warm-002-a1.log";
  ASSERT_TRUE(fs::remove(gone));
  const auto r = realign(golden_coefficients);
  expect_one_line_refusal(r);
  EXPECT_THAT(r.err, HasSubstr(gone.string() + ": does not exist"));
  EXPECT_THAT(r.err, HasSubstr("trial 2 of step warm"));
  EXPECT_FALSE(fs::exists(dir_ / "realign-1-coefficients"));
}

TEST_F(BenchRealign, HelpNamesEveryOption) {
  const auto r = bench({"realign", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* option : {"--campaign", "--store", "--coefficients", "--bench", "--out"}) {
    EXPECT_THAT(r.out, HasSubstr(option));
  }
}

}  // namespace
