// A stored campaign's report is a function of its store (docs/report-format.md): `bench report
// --campaign` gives the same report.md, report.csv, report.json, report.html and figures after
// the IMU is recalibrated in the same store and after the bench config is edited or deleted.
// Every step runs the built executable. (How an older store is read: tests/bench/cli_test.cpp.)
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "tests/process.hpp"
#include "tests/store_files.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::HasSubstr;

test_process::RunResult bench(std::vector<std::string> args) {
  args.insert(args.begin(), BENCH_EXECUTABLE);
  return test_process::run(std::move(args));
}

std::string file_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Every file a report writes (the figures included), by its path below `dir`.
std::vector<std::pair<std::string, std::string>> report_files(const fs::path& dir) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const char* name : {"report.md", "report.csv", "report.json", "report.html"})
    files.emplace_back(name, file_text(dir / name));
  std::vector<fs::path> figures;
  for (const auto& entry : fs::directory_iterator(dir / "figures"))
    figures.push_back(entry.path());
  std::sort(figures.begin(), figures.end());
  for (const fs::path& figure : figures)
    files.emplace_back("figures/" + figure.filename().string(), file_text(figure));
  return files;
}

void expect_same_report(const fs::path& expected, const fs::path& actual) {
  const auto a = report_files(expected);
  const auto b = report_files(actual);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].first, b[i].first);
    EXPECT_TRUE(a[i].second == b[i].second) << a[i].first << " differs";
  }
}

class ReportFromStore : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) /
           ("report_store_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // `bench report --campaign 1` of the store in DIR/run into DIR/NAME.
  fs::path report(const std::string& name, const std::vector<std::string>& more = {}) const {
    const fs::path out = dir_ / name;
    std::vector<std::string> args{
        "report", "--campaign", "1", "--store", (dir_ / "run/bench.sqlite").string(),
        "--out",  out.string()};
    args.insert(args.end(), more.begin(), more.end());
    const test_process::RunResult r = bench(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return out;
  }

  fs::path dir_;
};

// The short campaign of the store fixture (its verdicts PASS at the simulated IMU's 0.05 deg) (a
// temperature and a slope calibration, two cold and two warm starts with every compensation) on a
// copy of the simulated bench's config. The campaign stores the version of the software that ran
// it (bench --version's), and every report of it shows the stored version: the run's own, and one
// written later by `bench report` from the store (with the stored version changed, as an older
// build would have left it). One test, as each campaign run takes half a minute under ASan.
TEST_F(ReportFromStore, IsTheSameAfterARecalibrationAndWithoutTheBenchConfigWithItsVersion) {
  const fs::path config = dir_ / "config";
  fs::create_directories(config);
  fs::copy(fs::path(BENCH_SOURCE_DIR) / "configs/devices", config / "devices",
           fs::copy_options::recursive);
  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "configs/bench.sim.yaml", config / "bench.yaml");
  const test_process::RunResult run =
      bench({"run", std::string(BENCH_SOURCE_DIR) + "/tests/procedures/fixtures/store-v4.yaml",
             "--bench", (config / "bench.yaml").string(), "--out", (dir_ / "run").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const test_process::RunResult printed = bench({"--version"});
  ASSERT_EQ(printed.exit_code, 0) << printed.err;
  ASSERT_THAT(printed.out, testing::StartsWith("bench "));
  const std::string version = printed.out.substr(6, printed.out.size() - 7);  // less the '\n'
  const fs::path store = dir_ / "run/bench.sqlite";
  EXPECT_EQ(test_store::sql_text(store, "SELECT software_version FROM campaigns WHERE id = 1"),
            version);
  EXPECT_THAT(file_text(dir_ / "run/report.md"),
              HasSubstr("\n- Software version: " + version + "\n"));
  EXPECT_THAT(file_text(dir_ / "run/report.html"), HasSubstr("Software version: " + version));
  EXPECT_EQ(json::parse(file_text(dir_ / "run/report.json"))["campaign"]["software_version"],
            version);
  // What `bench run` wrote is what the store reports, with no campaign file.
  const fs::path first = report("first");
  expect_same_report(dir_ / "run", first);
  // The verdicts are the run's, judged against the accuracy of then and stored: a limit given
  // now (which every series would FAIL) does not re-judge them.
  expect_same_report(first, report("stricter", {"--accuracy", "0.0001"}));

  // A later recalibration of the same IMU in the same store: every cubic's slope term changes,
  // which moves every compensated cold-start trace (a constant would cancel in the traces,
  // which are relative to their first second).
  const fs::path sets = dir_ / "coefficients.json";
  ASSERT_EQ(bench({"coefficients", "export", "--store", (dir_ / "run/bench.sqlite").string(),
                   "--serial", "SIM-0001", "--out", sets.string()})
                .exit_code,
            0);
  json coefficients = json::parse(file_text(sets));
  for (json& set : coefficients["sets"]) {
    for (json& axis : set["axes"])
      axis["k"][1] = axis["k"][1].get<double>() * 3.0 + 1e-5;
  }
  std::ofstream(sets) << coefficients.dump();
  const test_process::RunResult imported = bench(
      {"coefficients", "import", sets.string(), "--store", (dir_ / "run/bench.sqlite").string()});
  ASSERT_EQ(imported.exit_code, 0) << imported.err;
  expect_same_report(first, report("recalibrated"));

  // The bench config edited (another accuracy, site and IMU rate), then deleted.
  std::string text = file_text(config / "bench.yaml");
  text += "\n# edited after the run\n";
  std::ofstream(config / "bench.yaml") << text;
  expect_same_report(first, report("edited"));
  fs::remove_all(config);
  expect_same_report(first, report("deleted"));

  // The version a report shows is the stored one.
  const std::string older = "0.0.9 (commit 0123456789ab)";
  test_store::sql_text(store,
                       "UPDATE campaigns SET software_version = '" + older + "' WHERE id = 1");
  ASSERT_EQ(test_store::sql_text(store, "SELECT software_version FROM campaigns WHERE id = 1"),
            older);
  const fs::path again = report("older-version");
  EXPECT_THAT(file_text(again / "report.md"), HasSubstr("\n- Software version: " + older + "\n"));
  EXPECT_EQ(json::parse(file_text(again / "report.json"))["campaign"]["software_version"], older);
}

}  // namespace
