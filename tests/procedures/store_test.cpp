#include "procedures/store.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include "devices/input_error.hpp"
#include "procedures/records.hpp"
#include "procedures/store/coefficient_files.hpp"
#include "procedures/store/record_columns.hpp"
#include "procedures/store/runner_lock.hpp"
#include "tests/store_files.hpp"

namespace {

namespace fs = std::filesystem;
using procedures::AlignmentRecord;
using procedures::AxisCoefficients;
using procedures::CalibrationPoint;
using procedures::CampaignRecord;
using procedures::CampaignState;
using procedures::CoefficientKind;
using procedures::CoefficientSet;
using procedures::CompensationSet;
using procedures::Outcome;
using procedures::Start;
using procedures::StepRecord;
using procedures::Store;
using procedures::TrialRecord;
using testing::HasSubstr;

// Values that any conversion on the way (text, float, REAL's integer storage) would change.
constexpr double third = 1.0 / 3.0;
constexpr double subnormal = std::numeric_limits<double>::denorm_min();
constexpr double lowest = std::numeric_limits<double>::lowest();
constexpr double negative_zero = -0.0;

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expect_same_bits(const std::vector<double>& expected, const std::vector<double>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(same_bits(expected[i], actual[i]))
        << "value " << i << ": expected " << expected[i] << ", got " << actual[i];
  }
}

CampaignRecord campaign_record(const std::string& name, const std::string& text = "steps: []\n",
                               const std::string& bench_file = "configs/bench.sim.yaml") {
  CampaignRecord c;
  c.name = name;
  c.file = "configs/campaigns/" + name + ".yaml";
  c.text = text;
  c.bench_file = bench_file;
  c.imu_serial = "IMU-0042";
  c.framed = true;
  c.imu_base_id = 0x1FFFFF00;
  c.imu_extended = true;
  c.imu_fd = true;
  c.imu_rate_hz = 400.0 + third;
  c.accuracy_deg = std::nextafter(0.05, 1.0);
  c.latitude_deg = -third;
  c.height_m = negative_zero;
  c.software_version = "0.1.0 (commit 0123456789ab-dirty)";
  return c;
}

StepRecord step_record(std::size_t index, const std::string& kind, std::size_t total_trials) {
  StepRecord s;
  s.index = index;
  s.name = kind + "-" + std::to_string(index);
  s.kind = kind;
  s.total_trials = total_trials;
  // A report's plan and a slope calibration's inputs, with awkward values.
  s.table = "Table " + std::to_string(index);
  s.start = index % 2 == 0 ? std::nullopt : std::optional(Start::restart);
  s.compensation = {CompensationSet::temperature_slope, CompensationSet::none};
  s.position_deg[0] = third;
  s.position_deg[1] = negative_zero;
  s.position_deg[2] = -90.0;
  s.temperatures_c = {-40.0 + third, subnormal, 60.0};
  s.starts_per_temperature = 3 + index;
  s.record_s = 1800.0 + third;
  s.verdicts = {Outcome::fail, Outcome::pass};
  return s;
}

// A trial whose every field depends on its key, with awkward doubles throughout.
TrialRecord make_trial(std::int64_t campaign_id, std::size_t step_index, std::size_t trial_index) {
  const double x = static_cast<double>(trial_index) + 10.0 * static_cast<double>(step_index);
  TrialRecord t;
  t.campaign_id = campaign_id;
  t.step_index = step_index;
  t.trial_index = trial_index;
  t.step_name = "series-" + std::to_string(step_index);
  t.start = trial_index % 2 == 0 ? Start::cold : Start::warm;
  t.outcome = trial_index % 3 == 2 ? Outcome::fail : Outcome::pass;
  t.message = t.outcome == Outcome::fail ? "heading error beyond the series' limit" : "";
  t.position_deg[0] = 0.1 * x;
  t.position_deg[1] = negative_zero;
  t.position_deg[2] = third + x;
  t.truth_heading_deg = std::nextafter(0.1 * x, 1e9);
  t.truth_pitch_deg = subnormal;
  t.truth_roll_deg = lowest;
  t.power_on_temp_c = -40.0 + x / 7.0;
  t.start_temp_c = 3.0;
  t.end_temp_c = 1e300;
  t.chamber_temp_c = -x;
  t.samples = 60000 + trial_index;
  t.lost_samples = trial_index;
  t.crc_errors = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  t.malformed_frames = 0;
  t.recording = "recordings/step" + std::to_string(step_index) + "-trial" +
                std::to_string(trial_index) + ".log";
  t.bench_start_s = 86400.0 * x + 0.125;
  const std::array<CompensationSet, 3> sets{CompensationSet::none, CompensationSet::temperature,
                                            CompensationSet::temperature_slope};
  for (std::size_t i = 0; i < sets.size(); ++i) {
    const double y = x + static_cast<double>(i) / 11.0;
    AlignmentRecord a;
    a.compensation = sets[i];
    a.outcome = i == 2 ? Outcome::error : Outcome::pass;
    a.message = i == 2 ? "no slope coefficients" : "";
    a.heading_deg = 90.0 + y / 1000.0;
    a.pitch_deg = negative_zero;
    a.roll_deg = -y * 1e-7;
    a.heading_sigma_deg = 0.0475 + y;
    a.pitch_sigma_deg = subnormal;
    a.roll_sigma_deg = third * y;
    a.heading_error_deg = -y / 3.0;
    a.pitch_error_deg = std::nextafter(0.0, -1.0);
    a.roll_error_deg = 1e-300 * y;
    a.slope_indicator_deg = -0.4123 - y;
    a.slope_indicator_sigma_deg = subnormal * (1.0 + y);
    a.note = i == 1 ? "eq. 16 not applied: no slope coefficients" : "";
    t.alignments.push_back(a);
  }
  return t;
}

// Every column of `table` holds the same value in both records (doubles bit for bit): the
// round trip covers each field the store keeps, a new one included, from the one table.
template <typename Record>
void expect_same_columns(const procedures::store::Table<Record>& table, const Record& expected,
                         const Record& actual) {
  for (const procedures::store::Column<Record>& c : table.columns) {
    EXPECT_TRUE(c.same(expected, actual)) << table.name << "." << c.name << " differs";
  }
}

void expect_same(const TrialRecord& expected, const TrialRecord& actual) {
  SCOPED_TRACE("step " + std::to_string(expected.step_index) + ", trial " +
               std::to_string(expected.trial_index));
  expect_same_columns(procedures::store::trials_table, expected, actual);
  ASSERT_EQ(expected.alignments.size(), actual.alignments.size());
  for (std::size_t i = 0; i < expected.alignments.size(); ++i) {
    expect_same_columns(procedures::store::alignments_table, expected.alignments[i],
                        actual.alignments[i]);
  }
}

// A coefficient set with distinct awkward values per axis; axes listed z, x, y when `shuffled`.
CoefficientSet make_set(const std::string& serial, CoefficientKind kind, std::int64_t campaign_id,
                        double seed, bool shuffled = false) {
  CoefficientSet set;
  set.imu_serial = serial;
  set.kind = kind;
  set.campaign_id = campaign_id;
  set.source = "campaign " + std::to_string(campaign_id) + ", step " + to_string(kind);
  for (const std::size_t axis :
       shuffled ? std::array<std::size_t, 3>{2, 0, 1} : std::array<std::size_t, 3>{0, 1, 2}) {
    const double a = seed + static_cast<double>(axis);
    AxisCoefficients c;
    c.axis = axis;
    if (procedures::is_triad(kind)) {
      // A triad's row: its bias, its row of k and their sigmas, with the awkward doubles.
      c.triad.bias = -2e-5 * a;
      c.triad.k[0] = third * 1e-5 * a;
      c.triad.k[1] = negative_zero;
      c.triad.k[2] = std::nextafter(4e-5 * a, 1.0);
      c.triad.bias_sigma = subnormal * a;
      c.triad.k_sigma[0] = 7e-7 / a;
      c.triad.k_sigma[1] = 8e-7;
      c.triad.k_sigma[2] = 9e-7 * a;
      c.triad.rms_residual = 1e-6 * a;
      c.triad.max_residual = 3e-6 * a;
      set.axes.push_back(c);
      continue;
    }
    c.cubic.k = {1.5e-3 * a, -third * 1e-5 * a, negative_zero, std::nextafter(4e-9 * a, 1.0)};
    c.cubic.x_min = -40.0 + third;
    c.cubic.x_max = 60.0 + a;
    c.cubic.rms_residual = subnormal * a;
    c.cubic.max_residual = 3e-5 / a;
    c.cubic.points = 100 + axis;
    if (kind == CoefficientKind::slope) {
      c.ambient_k[0] = 1e-7 * a;
      c.ambient_k[1] = negative_zero;
      c.ambient_k[2] = subnormal;
    }
    set.axes.push_back(c);
  }
  if (kind == CoefficientKind::slope) {
    // A set of the warm-up argument (schema version 9).
    set.thermal = {1000.0 * third, 1300.0 + seed};
    set.ambient_ref_c = 20.0 + third;
    set.ambient_min_c = negative_zero;
    set.ambient_max_c = 40.0 + seed;
  }
  return set;
}

std::vector<double> doubles_of(const CoefficientSet& set) {
  std::vector<double> v;
  for (const AxisCoefficients& a : set.axes) {
    v.insert(v.end(), a.cubic.k.begin(), a.cubic.k.end());
    v.insert(v.end(), {a.cubic.x_min, a.cubic.x_max, a.cubic.rms_residual, a.cubic.max_residual});
    const procedures::TriadRow& t = a.triad;
    v.insert(v.end(), {t.bias, t.k[0], t.k[1], t.k[2], t.bias_sigma, t.k_sigma[0], t.k_sigma[1],
                       t.k_sigma[2], t.rms_residual, t.max_residual});
    v.insert(v.end(), std::begin(a.ambient_k), std::end(a.ambient_k));
  }
  v.insert(v.end(), {set.thermal.on_tau_s, set.thermal.off_tau_s, set.ambient_ref_c,
                     set.ambient_min_c, set.ambient_max_c});
  return v;
}

// Everything but the source, which an import rewrites.
void expect_same_values(const CoefficientSet& expected, const CoefficientSet& actual) {
  EXPECT_EQ(expected.imu_serial, actual.imu_serial);
  EXPECT_EQ(expected.kind, actual.kind);
  ASSERT_EQ(expected.axes.size(), actual.axes.size());
  for (std::size_t i = 0; i < expected.axes.size(); ++i) {
    EXPECT_EQ(expected.axes[i].axis, actual.axes[i].axis);
    EXPECT_EQ(expected.axes[i].cubic.points, actual.axes[i].cubic.points);
  }
  expect_same_bits(doubles_of(expected), doubles_of(actual));
}

// The same set with its axes in x, y, z order, as the store gives them back.
CoefficientSet by_axis(CoefficientSet set) {
  std::sort(set.axes.begin(), set.axes.end(),
            [](const AxisCoefficients& a, const AxisCoefficients& b) { return a.axis < b.axis; });
  return set;
}

// Direct SQLite access, to look at the file behind the store's back.
class Sqlite {
 public:
  explicit Sqlite(const fs::path& file) {
    if (sqlite3_open(file.c_str(), &db_) != SQLITE_OK) {
      throw std::runtime_error("cannot open " + file.string());
    }
  }
  ~Sqlite() { sqlite3_close(db_); }
  Sqlite(const Sqlite&) = delete;
  Sqlite& operator=(const Sqlite&) = delete;

  void exec(const std::string& sql) {
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
      throw std::runtime_error(sqlite3_errmsg(db_));
    }
  }
  // The first column of the first row, as text.
  std::string text(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      throw std::runtime_error(sqlite3_errmsg(db_));
    }
    std::string out;
    if (sqlite3_step(stmt) == SQLITE_ROW) {
      const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt, 0));
      if (data != nullptr)
        out.assign(data, static_cast<std::size_t>(sqlite3_column_bytes(stmt, 0)));
    }
    sqlite3_finalize(stmt);
    return out;
  }

  // The first column of the first row, as SQLite's double (NaN for NULL or no row).
  double real(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      throw std::runtime_error(sqlite3_errmsg(db_));
    }
    double out = std::numeric_limits<double>::quiet_NaN();
    if (sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_type(stmt, 0) != SQLITE_NULL) {
      out = sqlite3_column_double(stmt, 0);
    }
    sqlite3_finalize(stmt);
    return out;
  }

 private:
  sqlite3* db_ = nullptr;
};

// Owns a fresh directory per test under testing::TempDir(), removed afterwards.
class StoreTest : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) /
           (std::string("store_") + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    file_ = dir_ / "bench.sqlite";
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write_text(const std::string& name, const std::string& text) const {
    fs::path file = dir_ / name;
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }

  // A campaign with a 10-trial series (step 0) and a 4-record calibration (step 1).
  std::int64_t create_campaign(Store& store, const std::string& name = "trials") const {
    return store.create_campaign(
        campaign_record(name),
        {step_record(0, "series", 10), step_record(1, "calibrate-temperature", 4)});
  }

  fs::path dir_;
  fs::path file_;
};

TEST_F(StoreTest, CreatesTheCurrentSchemaAndKeepsItOnReopen) {
  ASSERT_GE(Store::schema_version(), 1);
  { const Store store(file_); }
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(Store::schema_version()));
  { const Store store(file_); }
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(Store::schema_version()));
}

TEST_F(StoreTest, MigratesAVersion1StoreKeepingItsCampaigns) {
  std::int64_t id = 0;
  {
    Store store(file_);
    id = create_campaign(store);
    store.add_trial(make_trial(id, 0, 0));
  }
  // A store as version 1 left it: no monitor log and no queue yet, (migration 4) no indicator
  // sigma, notes or slope domains, and none of the columns of the versions after the scripts.
  Sqlite(file_).exec(test_store::drop_columns_after(4));
  Sqlite(file_).exec(
      "DROP TABLE monitor; DROP TABLE queue; "
      "ALTER TABLE alignments DROP COLUMN slope_indicator_sigma_deg; "
      "ALTER TABLE alignments DROP COLUMN note; "
      "ALTER TABLE coefficient_sets DROP COLUMN air_min_c; "
      "ALTER TABLE coefficient_sets DROP COLUMN air_max_c; PRAGMA user_version = 1");
  Store store(file_);
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(Store::schema_version()));
  ASSERT_TRUE(store.campaign(id));
  EXPECT_EQ(store.campaign(id)->name, "trials");
  EXPECT_TRUE(store.monitor(id).empty());
  const procedures::MonitorRecord record;
  store.add_monitor(id, std::span(&record, 1));
  EXPECT_EQ(store.monitor(id).size(), 1U);
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM queue"), "0");
  // Migration 4 rebuilt the trials table: the trial and its alignments are kept, a restart
  // start can be stored, and the new alignment columns read back.
  ASSERT_EQ(store.trials(id).size(), 1U);
  EXPECT_EQ(store.trials(id)[0].alignments.size(), make_trial(id, 0, 0).alignments.size());
  TrialRecord restart = make_trial(id, 0, 1);
  restart.start = procedures::Start::restart;
  restart.alignments.at(0).note = "eq. 16 not applied";
  restart.alignments.at(0).slope_indicator_sigma_deg = 0.009;
  store.add_trial(restart);
  const TrialRecord back = store.trials(id).at(1);
  EXPECT_EQ(back.start, procedures::Start::restart);
  EXPECT_EQ(back.alignments.at(0).note, "eq. 16 not applied");
  EXPECT_EQ(back.alignments.at(0).slope_indicator_sigma_deg, 0.009);
}

TEST_F(StoreTest, KeepsTheMonitorLogInOrderWithItsGaps) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<procedures::MonitorRecord> log(3);
  for (std::size_t i = 0; i < log.size(); ++i) {
    log[i].bench_time_s = 60.0 * static_cast<double>(i + 1);
    log[i].step_index = i;
    log[i].chamber_air_c = -40.0 + static_cast<double>(i);
    log[i].imu_temp_c = i == 1 ? nan : 20.0 + 0.1 * static_cast<double>(i);
    log[i].samples = i == 1 ? 0 : 12000;
    for (std::size_t axis = 0; axis < 3; ++axis) {
      log[i].accel_error_mps2[axis] = i == 1 ? nan : 1e-3 * static_cast<double>(axis + 1);
      log[i].position_deg[axis] = 90.0 * static_cast<double>(axis);
    }
  }
  store.add_monitor(id, std::span(log).first(2));
  store.add_monitor(id, std::span(log).last(1));
  const auto back = store.monitor(id);
  ASSERT_EQ(back.size(), 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(back[i].bench_time_s, log[i].bench_time_s);
    EXPECT_EQ(back[i].step_index, i);
    EXPECT_EQ(back[i].chamber_air_c, log[i].chamber_air_c);
    EXPECT_EQ(back[i].samples, log[i].samples);
    // NaN (no sample in the minute) reads back as NaN.
    EXPECT_EQ(std::isnan(back[i].imu_temp_c), i == 1);
    EXPECT_EQ(std::isnan(back[i].accel_error_mps2[2]), i == 1);
    EXPECT_EQ(back[i].position_deg[2], 180.0);
  }
  EXPECT_EQ(back[2].accel_error_mps2[1], 2e-3);
  EXPECT_TRUE(store.monitor(id + 1).empty());
}

TEST_F(StoreTest, UsesWriteAheadLog) {
  const Store store(file_);
  EXPECT_EQ(Sqlite(file_).text("PRAGMA journal_mode"), "wal");
}

TEST_F(StoreTest, RefusesANewerSchemaAndLeavesItAlone) {
  { const Store store(file_); }
  const int newer = Store::schema_version() + 1;
  Sqlite(file_).exec("PRAGMA user_version = " + std::to_string(newer));
  try {
    const Store store(file_);
    ADD_FAILURE() << "opened a store of a newer schema";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file_.string()));
    EXPECT_THAT(e.what(), HasSubstr("version " + std::to_string(newer)));
    EXPECT_THAT(e.what(), HasSubstr("version " + std::to_string(Store::schema_version())));
  }
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(newer));
}

// A negative version is no schema any build wrote: refused like a newer one, by a writer and a
// reader, never migrated (there is no migration from it) and left as it was.
TEST_F(StoreTest, RefusesANegativeSchemaAndLeavesItAlone) {
  { const Store store(file_); }
  for (const int version : {-1, -7, std::numeric_limits<int>::min()}) {
    SCOPED_TRACE(version);
    Sqlite(file_).exec("PRAGMA user_version = " + std::to_string(version));
    for (const procedures::StoreAccess access :
         {procedures::StoreAccess::write, procedures::StoreAccess::read}) {
      try {
        const Store store(file_, access);
        ADD_FAILURE() << "opened a store of a negative schema";
      } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(),
                    HasSubstr(file_.string() + ": store schema version " + std::to_string(version) +
                              " is not a version any build writes"));
      }
    }
    EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(version));
  }
}

// The whole file's bytes.
std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A read-only open creates nothing, migrates nothing and writes nothing: an older store is
// refused with its version (StoreMigrationNeeded) and left byte for byte as it was; a current
// one reads, and takes no write.
TEST_F(StoreTest, AReadOnlyOpenNeverCreatesMigratesOrWrites) {
  using procedures::StoreAccess;
  EXPECT_THROW(Store(file_, StoreAccess::read), std::runtime_error);
  EXPECT_FALSE(fs::exists(file_));

  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "tests/procedures/fixtures/store-v4.sqlite", file_);
  const std::string before = bytes_of(file_);
  try {
    const Store store(file_, StoreAccess::read);
    ADD_FAILURE() << "read an older store without migrating it";
  } catch (const procedures::StoreMigrationNeeded& e) {
    EXPECT_EQ(e.version(), 4);
    EXPECT_THAT(e.what(), HasSubstr(file_.string() +
                                    ": store schema version 4 is older than this "
                                    "build's version " +
                                    std::to_string(Store::schema_version()) +
                                    ", and a read-only open does not migrate it"));
  }
  EXPECT_EQ(bytes_of(file_), before);
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), "4");

  // A writer migrates it, and says from which version.
  {
    const Store writer(file_);
    EXPECT_EQ(writer.opened_version(), 4);
  }
  EXPECT_EQ(Store(file_).opened_version(), Store::schema_version());
  {
    Store reader(file_, StoreAccess::read);
    ASSERT_EQ(reader.campaigns().size(), 1U);
    const std::int64_t id = reader.campaigns()[0].id;
    const std::size_t events = reader.events(id).size();
    const std::string current = bytes_of(file_);
    EXPECT_THROW(reader.add_event(id, 0.0, "campaign", "a write"), procedures::StoreError);
    EXPECT_EQ(bytes_of(file_), current);
    EXPECT_EQ(reader.events(id).size(), events);
  }
  // Nothing is left beside it either: its connection removes the -wal and -shm it opened.
  EXPECT_FALSE(fs::exists(fs::path(file_) += "-wal"));
  EXPECT_FALSE(fs::exists(fs::path(file_) += "-shm"));
}

// A store is a regular file: a device, a FIFO or a directory (or a link to one) is refused
// before SQLite opens it, so that no journal is made beside it. A link to a regular store is
// followed, its -wal beside the file it names.
TEST_F(StoreTest, RefusesAStoreThatIsNotARegularFile) {
  const fs::path fifo = dir_ / "fifo.sqlite";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_symlink("/dev/null", dir_ / "null.sqlite");
  fs::create_directories(dir_ / "dir.sqlite");
  const std::vector<std::pair<fs::path, std::string>> cases{
      {fifo, "a FIFO (named pipe)"},
      {dir_ / "null.sqlite", "a character device"},
      {dir_ / "dir.sqlite", "a directory"}};
  for (const auto& [file, kind] : cases) {
    for (const procedures::StoreAccess access :
         {procedures::StoreAccess::write, procedures::StoreAccess::read}) {
      SCOPED_TRACE(file.string());
      try {
        const Store store(file, access);
        ADD_FAILURE() << "opened what is not a regular file as a store";
      } catch (const std::runtime_error& e) {
        EXPECT_THAT(e.what(), HasSubstr(file.string() + ": is " + kind +
                                        ", not a store file (a store is a regular file)"));
      }
    }
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir_))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"dir.sqlite", "fifo.sqlite", "null.sqlite"}));

  fs::create_directories(dir_ / "data");
  fs::create_symlink("data/bench.sqlite", dir_ / "link.sqlite");
  {
    Store store(dir_ / "link.sqlite");
    create_campaign(store);
    EXPECT_TRUE(fs::exists(dir_ / "data" / "bench.sqlite-wal"));
  }
  EXPECT_EQ(Store(dir_ / "data" / "bench.sqlite").campaigns().size(), 1U);
}

// One runner at a time owns a store: a second lock of it (from this process or another) is
// refused naming the holder, and the store's lock is one whatever path reaches it.
TEST_F(StoreTest, OneRunnerLockOfAStoreAtATime) {
  { const Store store(file_); }
  fs::create_symlink("bench.sqlite", dir_ / "link.sqlite");
  std::optional<procedures::RunnerLock> first(std::in_place, file_);
  EXPECT_EQ(procedures::RunnerLock::file_of(dir_ / "link.sqlite"),
            fs::canonical(file_).string() + ".lock");
  for (const fs::path& path : {file_, dir_ / "link.sqlite"}) {
    try {
      const procedures::RunnerLock second(path);
      ADD_FAILURE() << "a second runner locked " << path;
    } catch (const procedures::StoreBusy& e) {
      EXPECT_THAT(e.what(), HasSubstr(path.string() +
                                      ": the store is in use by another campaign "
                                      "runner (pid " +
                                      std::to_string(::getpid()) + " (" +
                                      program_invocation_short_name + ") since 20"));
      EXPECT_THAT(e.what(), HasSubstr("one runner at a time owns a store"));
    }
  }
  // Another process is refused alike; once the holder lets go, the lock is free again.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      const procedures::RunnerLock other(file_);
    } catch (const procedures::StoreBusy&) {
      ::_exit(3);
    }
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 3);
  first.reset();
  EXPECT_EQ(bytes_of(procedures::RunnerLock::file_of(file_)), "");
  const procedures::RunnerLock again(file_);
}

TEST_F(StoreTest, RefusesAFileThatIsNotSqliteAndLeavesItAlone) {
  const std::string text(4096, 'x');
  const fs::path file = write_text("notes.txt", text);
  try {
    const Store store(file);
    ADD_FAILURE() << "opened a text file as a store";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string()));
    EXPECT_THAT(e.what(), HasSubstr("not an SQLite database"));
  }
  std::ifstream in(file, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), text);
}

// A page gone bad: the store still opens (its schema page is whole), its check says it is
// corrupt, and a read of the bad table fails with a message that names the file and the
// statement whole (its verb and table), never a cut of the SQL.
TEST_F(StoreTest, ChecksFindACorruptPageAndErrorsNameTheStatementWhole) {
  {
    Store store(file_);
    for (int i = 0; i < 20; ++i)
      create_campaign(store, "campaign " + std::to_string(i));
  }
  test_store::corrupt_table_page(file_, "campaigns");
  Store store(file_);
  try {
    store.check();
    ADD_FAILURE() << "the check passed a corrupt store";
  } catch (const procedures::StoreError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file_.string() + ": the store is corrupt"));
    EXPECT_TRUE(e.unwritable());
  }
  try {
    store.campaigns();
    ADD_FAILURE() << "read a corrupt table";
  } catch (const procedures::StoreError& e) {
    EXPECT_THAT(e.what(), testing::EndsWith("(in SELECT FROM campaigns)"));
    EXPECT_THAT(e.what(), HasSubstr("malformed"));
    EXPECT_EQ(e.code(), SQLITE_CORRUPT);
  }
}

// A store that cannot be written is found by the check, before any write is tried.
TEST_F(StoreTest, ChecksFindAReadOnlyStore) {
  {
    Store store(file_);
    create_campaign(store);
  }
  const test_store::ReadOnlyFile read_only(file_);
  if (!read_only.ok()) GTEST_SKIP() << "this filesystem cannot make a file read-only for root";
  try {
    Store store(file_);
    store.check();
    ADD_FAILURE() << "the check passed a read-only store";
  } catch (const procedures::StoreError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file_.string()));
    EXPECT_THAT(e.what(), HasSubstr("read-only"));
    EXPECT_TRUE(e.unwritable());
  }
}

// A whole, writable store passes its check, and the check leaves nothing behind.
TEST_F(StoreTest, ChecksPassAGoodStoreAndChangeNothing) {
  Store store(file_);
  create_campaign(store);
  store.check();
  store.check();
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM sqlite_master WHERE name LIKE '%check%'"),
            "0");
  EXPECT_EQ(store.campaigns().size(), 1U);
}

TEST_F(StoreTest, RefusesTheDatabaseOfAnotherProgram) {
  Sqlite(file_).exec("CREATE TABLE contacts (name TEXT)");
  try {
    const Store store(file_);
    ADD_FAILURE() << "opened another program's database as a store";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file_.string()));
    EXPECT_THAT(e.what(), HasSubstr("not a bench store"));
  }
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM sqlite_master"), "1");
  EXPECT_EQ(Sqlite(file_).text("PRAGMA journal_mode"), "delete");
}

TEST_F(StoreTest, CampaignsAndStepsRoundTrip) {
  std::int64_t first = 0;
  std::int64_t second = 0;
  {
    Store store(file_);
    first = store.create_campaign(campaign_record("first", "name: first\nsteps: []\n"),
                                  {step_record(0, "soak", 0), step_record(1, "series", 12)});
    second = store.create_campaign(campaign_record("second"), {});
    store.finish_campaign(first, CampaignState::aborted, "stopped by the operator", third * 1e5,
                          std::nextafter(3600.0, 0.0));
  }
  const Store store(file_);
  const std::optional<CampaignRecord> c = store.campaign(first);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->id, first);
  EXPECT_EQ(c->name, "first");
  EXPECT_EQ(c->file, "configs/campaigns/first.yaml");
  EXPECT_EQ(c->text, "name: first\nsteps: []\n");
  EXPECT_EQ(c->bench_file, "configs/bench.sim.yaml");
  EXPECT_EQ(c->imu_serial, "IMU-0042");
  EXPECT_EQ(c->state, CampaignState::aborted);
  EXPECT_EQ(c->message, "stopped by the operator");
  EXPECT_THAT(c->created_utc,
              testing::MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}"
                                    "\\.[0-9]{3}Z"));
  expect_same_bits({third * 1e5, std::nextafter(3600.0, 0.0)},
                   {c->bench_duration_s, c->wall_duration_s});
  CampaignRecord expected = campaign_record("first", "name: first\nsteps: []\n");
  expected.state = CampaignState::aborted;
  expected.message = "stopped by the operator";
  expected.created_utc = c->created_utc;
  expected.bench_duration_s = third * 1e5;
  expected.wall_duration_s = std::nextafter(3600.0, 0.0);
  expect_same_columns(procedures::store::campaigns_table, expected, *c);

  const std::vector<CampaignRecord> all = store.campaigns();
  ASSERT_EQ(all.size(), 2U);
  EXPECT_EQ(all[0].id, first);
  EXPECT_EQ(all[1].id, second);
  EXPECT_EQ(all[1].state, CampaignState::running);
  EXPECT_EQ(all[1].message, "");
  EXPECT_FALSE(store.campaign(second + 1).has_value());

  const std::vector<StepRecord> steps = store.steps(first);
  ASSERT_EQ(steps.size(), 2U);
  EXPECT_EQ(steps[1].index, 1U);
  EXPECT_EQ(steps[1].name, "series-1");
  EXPECT_EQ(steps[1].kind, "series");
  EXPECT_EQ(steps[1].total_trials, 12U);
  EXPECT_EQ(steps[1].done_trials, 0U);
  EXPECT_FALSE(steps[1].done);
  expect_same_columns(procedures::store::steps_table, step_record(0, "soak", 0), steps[0]);
  expect_same_columns(procedures::store::steps_table, step_record(1, "series", 12), steps[1]);
  EXPECT_TRUE(store.steps(second).empty());
}

TEST_F(StoreTest, FinishingAnUnknownCampaignOrStepThrows) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  EXPECT_THROW(store.finish_campaign(id + 1, CampaignState::complete, "", 0.0, 0.0),
               std::runtime_error);
  EXPECT_THROW(store.finish_step(id, 2), std::runtime_error);
}

TEST_F(StoreTest, TrialsRoundTripBitExactInStepAndTrialOrder) {
  std::int64_t id = 0;
  {
    Store store(file_);
    id = create_campaign(store);
    // Stored out of order: reading gives (step, trial) order.
    for (const std::size_t trial : {2U, 0U, 1U})
      store.add_trial(make_trial(id, 0, trial));
    store.add_trial(make_trial(id, 1, 0));
  }
  const Store store(file_);
  const std::vector<TrialRecord> trials = store.trials(id);
  ASSERT_EQ(trials.size(), 4U);
  expect_same(make_trial(id, 0, 0), trials[0]);
  expect_same(make_trial(id, 0, 1), trials[1]);
  expect_same(make_trial(id, 0, 2), trials[2]);
  expect_same(make_trial(id, 1, 0), trials[3]);

  const std::vector<TrialRecord> step1 = store.trials(id, 1);
  ASSERT_EQ(step1.size(), 1U);
  expect_same(make_trial(id, 1, 0), step1[0]);
  EXPECT_TRUE(store.trials(id + 1).empty());
}

// An alignment names the sets it was compensated with, and they stay what they were when a later
// calibration of the same IMU stores newer ones (what a report compensates its traces with).
TEST_F(StoreTest, AlignmentsKeepTheCoefficientSetsTheyUsed) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  store.add_coefficients(make_set("IMU-0042", CoefficientKind::temperature, id, 1.0));
  store.add_coefficients(make_set("IMU-0042", CoefficientKind::slope, id, 2.0));
  const CoefficientSet temperature =
      *store.latest_coefficients("IMU-0042", CoefficientKind::temperature);
  const CoefficientSet slope = *store.latest_coefficients("IMU-0042", CoefficientKind::slope);
  TrialRecord trial = make_trial(id, 0, 0);
  trial.alignments[1].temperature_set_id = temperature.id;
  trial.alignments[2].temperature_set_id = temperature.id;
  trial.alignments[2].slope_set_id = slope.id;
  store.add_trial(trial);
  store.add_coefficients(make_set("IMU-0042", CoefficientKind::temperature, id, 7.0));

  const TrialRecord back = store.trials(id).at(0);
  expect_same(trial, back);
  EXPECT_EQ(back.alignments[0].temperature_set_id, 0);
  ASSERT_NE(store.latest_coefficients("IMU-0042", CoefficientKind::temperature)->id,
            temperature.id);
  const std::optional<CoefficientSet> used =
      store.coefficient_set(back.alignments[2].temperature_set_id);
  ASSERT_TRUE(used);
  expect_same_values(temperature, *used);
  EXPECT_FALSE(store.coefficient_set(999).has_value());
  // A set id the store does not hold is refused (its foreign key), and nothing is stored.
  TrialRecord dangling = make_trial(id, 0, 1);
  dangling.alignments[1].temperature_set_id = 999;
  EXPECT_THROW(store.add_trial(dangling), procedures::StoreError);
  EXPECT_EQ(store.trials(id).size(), 1U);
}

TEST_F(StoreTest, NanReadsBackAsNan) {
  // SQLite keeps no NaN (it stores NULL), so only "not a number" survives, not its bits.
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  TrialRecord trial = make_trial(id, 0, 0);
  trial.alignments[2].heading_deg = std::numeric_limits<double>::quiet_NaN();
  store.add_trial(trial);
  EXPECT_TRUE(std::isnan(store.trials(id)[0].alignments[2].heading_deg));
}

TEST_F(StoreTest, RefusesADuplicateTrialAndLeavesTheStoreUnchanged) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  store.add_trial(make_trial(id, 0, 3));
  TrialRecord again = make_trial(id, 0, 3);
  again.message = "a second attempt";
  again.alignments.push_back(again.alignments[0]);
  try {
    store.add_trial(again);
    ADD_FAILURE() << "stored a trial twice";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file_.string()));
    EXPECT_THAT(e.what(),
                HasSubstr("campaign " + std::to_string(id) + ", step 0, trial 3 is already"));
  }
  const std::vector<TrialRecord> trials = store.trials(id);
  ASSERT_EQ(trials.size(), 1U);
  expect_same(make_trial(id, 0, 3), trials[0]);
  EXPECT_EQ(store.steps(id)[0].done_trials, 1U);
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM alignments"), "3");
}

TEST_F(StoreTest, RefusesATrialOfAnUnknownStep) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  EXPECT_THROW(store.add_trial(make_trial(id, 5, 0)), std::runtime_error);
  EXPECT_THROW(store.add_trial(make_trial(id + 1, 0, 0)), std::runtime_error);
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM trials"), "0");
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM alignments"), "0");
}

TEST_F(StoreTest, CountsStepProgress) {
  Store store(file_);
  const std::int64_t id = create_campaign(store);
  for (std::size_t i = 0; i < 3; ++i)
    store.add_trial(make_trial(id, 0, i));
  store.add_calibration_points(id, 1, 0, {});
  store.finish_step(id, 0);
  const std::vector<StepRecord> steps = store.steps(id);
  ASSERT_EQ(steps.size(), 2U);
  EXPECT_EQ(steps[0].done_trials, 3U);
  EXPECT_TRUE(steps[0].done);
  EXPECT_EQ(steps[1].done_trials, 1U);
  EXPECT_FALSE(steps[1].done);
}

TEST_F(StoreTest, CalibrationPointsRoundTripAndARecordIsStoredOnce) {
  std::int64_t id = 0;
  std::vector<CalibrationPoint> record0(3);
  for (std::size_t i = 0; i < record0.size(); ++i) {
    const double x = static_cast<double>(i);
    record0[i].record = 0;
    record0[i].argument = -40.0 + 0.01 * x;
    record0[i].bias[0] = 1e-3 * third * x;
    record0[i].bias[1] = negative_zero;
    record0[i].bias[2] = subnormal;
    record0[i].samples = 200 + i;
  }
  std::vector<CalibrationPoint> record1(1, record0[1]);
  record1[0].record = 1;
  procedures::CalibrationRecordInfo info;
  info.power_history.intervals_s = {-14400.0 * third, 1800.0, negative_zero, -subnormal};
  info.power_on_temp_c = 19.0 + third;
  {
    Store store(file_);
    id = create_campaign(store);
    store.add_calibration_points(id, 1, 1, record1, info);
    store.add_calibration_points(id, 1, 0, record0);
    EXPECT_THROW(store.add_calibration_points(id, 1, 0, record0), std::runtime_error);
    EXPECT_THROW(store.add_calibration_points(id, 7, 0, record0), std::runtime_error);
  }
  const Store store(file_);
  const std::vector<CalibrationPoint> points = store.calibration_points(id, 1);
  std::vector<CalibrationPoint> expected = record0;
  expected.push_back(record1[0]);
  ASSERT_EQ(points.size(), expected.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(points[i].record, expected[i].record);
    EXPECT_EQ(points[i].samples, expected[i].samples);
    expect_same_bits(
        {expected[i].argument, expected[i].bias[0], expected[i].bias[1], expected[i].bias[2]},
        {points[i].argument, points[i].bias[0], points[i].bias[1], points[i].bias[2]});
  }
  EXPECT_EQ(store.steps(id)[1].done_trials, 2U);
  EXPECT_TRUE(store.calibration_points(id, 0).empty());
  // What a record holds beside its points: a record stored without it reads as not known.
  const auto records = store.calibration_records(id, 1);
  ASSERT_EQ(records.size(), 2U);
  expect_same_bits(info.power_history.intervals_s, records.at(1).power_history.intervals_s);
  expect_same_bits({info.power_on_temp_c}, {records.at(1).power_on_temp_c});
  EXPECT_TRUE(records.at(0).power_history.intervals_s.empty());
  EXPECT_TRUE(std::isnan(records.at(0).power_on_temp_c));
}

// The runner then compares the stored text with the files' (a changed one refuses the resume),
// so the lookup is by the campaign file as given, whatever its stored text.
TEST_F(StoreTest, UnfinishedIsTheLatestRunningCampaignOfThatFileAndBench) {
  const std::string bench = "configs/bench.sim.yaml";
  Store store(file_);
  const auto add = [&](const std::string& text, const std::string& bench_file) {
    return store.create_campaign(campaign_record("overnight", text, bench_file), {});
  };
  const std::int64_t older = add("name: overnight\n", bench);
  const std::int64_t newer = add("name: overnight\nsteps: []\n", bench);
  add("name: overnight\n", "configs/bench.lab.yaml");
  store.create_campaign(campaign_record("other", "name: overnight\n", bench), {});
  const std::int64_t finished = add("name: overnight\n", bench);
  store.finish_campaign(finished, CampaignState::complete, "", 1.0, 1.0);
  const std::string file = campaign_record("overnight").file;

  std::optional<CampaignRecord> found = store.unfinished(file, bench);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->id, newer);

  store.finish_campaign(newer, CampaignState::error, "turntable fault", 1.0, 1.0);
  found = store.unfinished(file, bench);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->id, older);

  EXPECT_FALSE(store.unfinished("configs/campaigns/none.yaml", bench).has_value());
}

TEST_F(StoreTest, LatestCoefficientsAreTheNewestOfThatImuAndKind) {
  std::int64_t id = 0;
  {
    Store store(file_);
    id = create_campaign(store);
    store.add_coefficients(make_set("IMU-1", CoefficientKind::temperature, id, 1.0));
    store.add_coefficients(make_set("IMU-1", CoefficientKind::slope, id, 2.0));
    store.add_coefficients(make_set("IMU-1", CoefficientKind::temperature, 0, 3.0, true));
    store.add_coefficients(make_set("IMU-2", CoefficientKind::temperature, id, 4.0));
  }
  const Store store(file_);
  const auto temperature = store.latest_coefficients("IMU-1", CoefficientKind::temperature);
  ASSERT_TRUE(temperature.has_value());
  const CoefficientSet expected =
      by_axis(make_set("IMU-1", CoefficientKind::temperature, 0, 3.0, true));
  expect_same_values(expected, *temperature);
  EXPECT_EQ(temperature->campaign_id, 0);
  EXPECT_EQ(temperature->source, expected.source);

  const auto slope = store.latest_coefficients("IMU-1", CoefficientKind::slope);
  ASSERT_TRUE(slope.has_value());
  expect_same_values(make_set("IMU-1", CoefficientKind::slope, id, 2.0), *slope);
  EXPECT_EQ(slope->campaign_id, id);
  EXPECT_FALSE(store.latest_coefficients("IMU-3", CoefficientKind::slope).has_value());

  const std::vector<CoefficientSet> fitted = store.campaign_coefficients(id);
  ASSERT_EQ(fitted.size(), 3U);
  expect_same_values(make_set("IMU-1", CoefficientKind::temperature, id, 1.0), fitted[0]);
  expect_same_values(make_set("IMU-1", CoefficientKind::slope, id, 2.0), fitted[1]);
  expect_same_values(make_set("IMU-2", CoefficientKind::temperature, id, 4.0), fitted[2]);
}

TEST_F(StoreTest, TriadSetsRoundTripAndAVersion6StoreTakesThem) {
  std::int64_t id = 0;
  {
    Store store(file_);
    id = create_campaign(store);
    store.add_coefficients(make_set("IMU-1", CoefficientKind::temperature, id, 1.0));
  }
  // A store as version 6 left it: no triad columns (nor any of the versions after), and a CHECK
  // that knows two kinds.
  std::string sql = test_store::drop_columns_after(6);
  sql += R"sql(
CREATE TABLE coefficient_sets_v6 (
  id INTEGER PRIMARY KEY,
  imu_serial TEXT NOT NULL,
  kind TEXT NOT NULL CHECK (kind IN ('temperature', 'slope')),
  campaign_id INTEGER REFERENCES campaigns (id),
  source TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  air_min_c ANY,
  air_max_c ANY
) STRICT;
INSERT INTO coefficient_sets_v6 SELECT * FROM coefficient_sets;
DROP TABLE coefficient_sets;
ALTER TABLE coefficient_sets_v6 RENAME TO coefficient_sets;
PRAGMA user_version = 6;)sql";
  Sqlite(file_).exec("PRAGMA foreign_keys = OFF;" + sql);
  Store store(file_);
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(Store::schema_version()));
  // The set stored before is kept, and both triad kinds now store and read back bit for bit.
  const auto temperature = store.latest_coefficients("IMU-1", CoefficientKind::temperature);
  ASSERT_TRUE(temperature);
  expect_same_values(make_set("IMU-1", CoefficientKind::temperature, id, 1.0), *temperature);
  for (const CoefficientKind kind :
       {CoefficientKind::accelerometer_triad, CoefficientKind::gyro_triad}) {
    store.add_coefficients(make_set("IMU-1", kind, id, 5.0, true));
    const auto back = store.latest_coefficients("IMU-1", kind);
    ASSERT_TRUE(back);
    expect_same_values(by_axis(make_set("IMU-1", kind, id, 5.0, true)), *back);
  }
  // A triad with a non-finite value is refused like a cubic.
  CoefficientSet broken = make_set("IMU-1", CoefficientKind::gyro_triad, id, 5.0);
  broken.axes[1].triad.k_sigma[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(store.add_coefficients(broken), std::invalid_argument);
}

TEST_F(StoreTest, RefusesCoefficientsWithoutThreeDistinctAxes) {
  Store store(file_);
  CoefficientSet two_axes = make_set("IMU-1", CoefficientKind::temperature, 0, 1.0);
  two_axes.axes.pop_back();
  EXPECT_THROW(store.add_coefficients(two_axes), std::invalid_argument);
  CoefficientSet repeated = make_set("IMU-1", CoefficientKind::temperature, 0, 1.0);
  repeated.axes[2].axis = 0;
  EXPECT_THROW(store.add_coefficients(repeated), std::invalid_argument);
  EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM coefficient_sets"), "0");
}

TEST_F(StoreTest, EventsRoundTripOldestFirst) {
  std::int64_t id = 0;
  {
    Store store(file_);
    id = create_campaign(store);
    store.add_event(id, third, "step", "series-0 started");
    store.add_event(id, negative_zero, "fault", "turntable: no answer");
    EXPECT_THROW(store.add_event(id + 1, 0.0, "step", "no such campaign"), std::runtime_error);
  }
  const Store store(file_);
  const std::vector<procedures::EventRecord> events = store.events(id);
  ASSERT_EQ(events.size(), 2U);
  EXPECT_LT(events[0].id, events[1].id);
  EXPECT_EQ(events[0].kind, "step");
  EXPECT_EQ(events[0].message, "series-0 started");
  EXPECT_EQ(events[1].kind, "fault");
  EXPECT_EQ(events[1].message, "turntable: no answer");
  EXPECT_THAT(events[1].wall_utc,
              testing::MatchesRegex("[0-9]{4}-[0-9-]{5}T[0-9:]{8}\\.[0-9]{3}Z"));
  expect_same_bits({third, negative_zero}, {events[0].bench_time_s, events[1].bench_time_s});
}

// Commits trials of step 0 from where the store stands, writing one byte to `ack_fd` after each
// commit, until the parent kills the process.
[[noreturn]] void commit_until_killed(const fs::path& file, std::int64_t campaign_id, int ack_fd) {
  try {
    Store store(file);
    for (std::size_t i = store.steps(campaign_id)[0].done_trials;; ++i) {
      store.add_trial(make_trial(campaign_id, 0, i));
      const char ack = 'c';
      if (::write(ack_fd, &ack, 1) != 1) ::_exit(3);
    }
  } catch (...) {
    ::_exit(2);
  }
}

TEST_F(StoreTest, KillDuringCommitsLosesNothingCommittedAndLeavesNothingPartial) {
  std::int64_t id = 0;
  {
    // Closed before any fork: an SQLite connection must not cross a fork.
    Store store(file_);
    id = store.create_campaign(campaign_record("durability"), {step_record(0, "series", 1000)});
  }
  std::size_t committed = 0;
  // The child commits back to back, so SIGKILL mostly lands inside a transaction (its writes
  // and fsyncs are most of the loop); several rounds with different counts vary the moment.
  for (int round = 0; round < 8; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    std::array<int, 2> fds{};
    ASSERT_EQ(::pipe(fds.data()), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      commit_until_killed(file_, id, fds[1]);
    }
    ::close(fds[1]);
    const std::size_t acknowledged = 1 + static_cast<std::size_t>(round * 5 % 7);
    std::size_t received = 0;
    char ack = 0;
    while (received < acknowledged && ::read(fds[0], &ack, 1) == 1)
      ++received;
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_EQ(received, acknowledged) << "the child stopped on its own, status " << status;
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    // The child does not wait for its acknowledgements to be read: those of the commits it made
    // before the kill landed are still in the pipe.
    while (::read(fds[0], &ack, 1) == 1)
      ++received;
    ::close(fds[0]);

    const Store store(file_);
    const std::vector<TrialRecord> trials = store.trials(id);
    // Every acknowledged commit is there; at most the one in flight when killed is added.
    ASSERT_GE(trials.size(), committed + received);
    ASSERT_LE(trials.size(), committed + received + 1);
    for (std::size_t i = 0; i < trials.size(); ++i)
      expect_same(make_trial(id, 0, i), trials[i]);
    EXPECT_EQ(store.steps(id)[0].done_trials, trials.size());
    EXPECT_EQ(Sqlite(file_).text("SELECT count(*) FROM alignments"),
              std::to_string(3 * trials.size()));
    committed = trials.size();
  }
}

// ---------------------------------------------------------------------------------------------
// Coefficient files

class CoefficientsFile : public StoreTest {};

// Any finite double, by its bits: subnormals, huge and tiny magnitudes, both signs.
std::vector<CoefficientSet> random_sets(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto any_finite = [&rng] {
    for (;;) {
      const double value = std::bit_cast<double>(rng());
      if (std::isfinite(value)) return value;
    }
  };
  std::vector<CoefficientSet> sets{make_set("0012", CoefficientKind::temperature, 3, 1.0),
                                   make_set("null", CoefficientKind::slope, 4, 2.0, true),
                                   make_set("0012", CoefficientKind::accelerometer_triad, 3, 3.0),
                                   make_set("0012", CoefficientKind::gyro_triad, 3, 4.0, true)};
  sets[1].source = "";
  for (CoefficientSet& set : sets) {
    for (AxisCoefficients& axis : set.axes) {
      if (procedures::is_triad(set.kind)) {
        // Any bits within what a triad may hold (|k| <= procedures::max_triad_k).
        for (double& k : axis.triad.k)
          k = std::fmod(any_finite(), procedures::max_triad_k);
        axis.triad.bias = any_finite();
        continue;
      }
      for (double& k : axis.cubic.k)
        k = any_finite();
      // Any range that is one: x_max above x_min, x_min just below it.
      do {
        axis.cubic.x_max = any_finite();
      } while (axis.cubic.x_max == lowest);
      axis.cubic.x_min = std::nextafter(axis.cubic.x_max, lowest);
    }
  }
  return sets;
}

TEST_F(CoefficientsFile, RoundTripIsExactInYamlAndJson) {
  for (const std::string name : {"coefficients.yaml", "coefficients.yml", "coefficients.json"}) {
    SCOPED_TRACE(name);
    const fs::path file = dir_ / name;
    const std::vector<CoefficientSet> sets = random_sets(20261213);
    procedures::export_coefficients(sets, file);
    EXPECT_FALSE(fs::exists(fs::path(file) += ".tmp"));
    const std::vector<CoefficientSet> read = procedures::import_coefficients(file);
    ASSERT_EQ(read.size(), sets.size());
    for (std::size_t i = 0; i < sets.size(); ++i) {
      expect_same_values(sets[i], read[i]);
      EXPECT_EQ(read[i].campaign_id, 0);
    }
    EXPECT_EQ(read[0].source, file.string() + " (" + sets[0].source + ")");
    EXPECT_EQ(read[1].source, file.string());
  }
}

TEST_F(CoefficientsFile, RefusesAnotherExtension) {
  const std::vector<CoefficientSet> sets{make_set("IMU-1", CoefficientKind::slope, 0, 1.0)};
  EXPECT_THROW(procedures::export_coefficients(sets, dir_ / "coefficients.txt"),
               std::runtime_error);
  EXPECT_THROW(procedures::import_coefficients(write_text("coefficients.txt", "")),
               devices::InputError);
}

// A valid YAML file, with `extra` appended to axis y's map and `drop` (a line) left out.
std::string yaml_text(const std::string& extra = "", const std::string& drop = "") {
  std::ostringstream out;
  out << "format: bench-coefficients\nversion: 1\nsets:\n  - imu_serial: \"IMU-7\"\n"
         "    kind: temperature\n    source: \"campaign 1, step cal\"\n    axes:\n";
  for (const std::string axis : {"x", "y", "z"}) {
    const std::string lines = "      - axis: " + axis +
                              "\n        k: [1.5e-3, -2.25e-5, 3.0e-7, -4.0e-9]\n"
                              "        x_min_c: -40\n        x_max_c: 60\n"
                              "        rms_residual_mps2: 1.0e-5\n"
                              "        max_residual_mps2: 3.0e-5\n        points: 100\n";
    std::istringstream in(lines);
    for (std::string line; std::getline(in, line);) {
      if (axis != "y" || line != drop) out << line << "\n";
    }
    if (axis == "y") out << extra;
  }
  return out.str();
}

// The 1-based line of the first line of `text` that starts with `start`.
int line_of(const std::string& text, const std::string& start) {
  std::istringstream in(text);
  int number = 1;
  for (std::string line; std::getline(in, line); ++number) {
    if (line.starts_with(start)) return number;
  }
  return 0;
}

void expect_input_error(const fs::path& file, const std::string& location,
                        const std::string& reason) {
  try {
    procedures::import_coefficients(file);
    ADD_FAILURE() << "accepted a file that should be refused at " << location;
  } catch (const devices::InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    EXPECT_EQ(e.location(), location);
    EXPECT_THAT(e.reason(), HasSubstr(reason));
    EXPECT_THAT(e.what(),
                HasSubstr(file.string() + (location.empty() ? "" : ":" + location) + ": "));
  }
}

TEST_F(CoefficientsFile, YamlErrorsNameFileLineAndKey) {
  const fs::path good = write_text("good.yaml", yaml_text());
  EXPECT_EQ(procedures::import_coefficients(good).size(), 1U);

  const std::string unknown = yaml_text("        offset: 1\n");
  expect_input_error(write_text("unknown.yaml", unknown),
                     std::to_string(line_of(unknown, "        offset")) + ":sets[0].axes[1].offset",
                     "unknown key");

  const std::string missing = yaml_text("", "        x_max_c: 60");
  expect_input_error(
      write_text("missing.yaml", missing),
      std::to_string(line_of(missing, "      - axis: y")) + ":sets[0].axes[1].x_max_c",
      "missing key");

  std::string not_number = yaml_text();
  not_number.replace(not_number.find("3.0e-7"), 6, "three");
  expect_input_error(write_text("not_number.yaml", not_number),
                     std::to_string(line_of(not_number, "        k:")) + ":sets[0].axes[0].k[2]",
                     "'three' is not a number");
}

// A triad set's axes in a file: a cubic's keys are refused there, three numbers for k, every
// key present, every number finite.
TEST_F(CoefficientsFile, TriadAxesAreCheckedLikeCubics) {
  const auto triad = [](const std::string& y_line) {
    std::string text =
        "format: bench-coefficients\nversion: 3\nsets:\n  - imu_serial: \"IMU-7\"\n"
        "    kind: gyro-triad\n    source: \"step r\"\n    axes:\n";
    for (const std::string axis : {"x", "y", "z"}) {
      text += "      - axis: " + axis + "\n";
      text += axis == "y" ? y_line : "        k: [1.0e-5, 2.0e-5, 3.0e-5]\n";
      text +=
          "        bias: 1.0e-8\n        bias_sigma: 1.0e-9\n"
          "        k_sigma: [1.0e-7, 1.0e-7, 1.0e-7]\n        rms_residual: 1.0e-8\n"
          "        max_residual: 2.0e-8\n";
    }
    return text;
  };
  const fs::path good = write_text("good.yaml", triad("        k: [1.0e-5, 2.0e-5, 3.0e-5]\n"));
  const std::vector<CoefficientSet> sets = procedures::import_coefficients(good);
  ASSERT_EQ(sets.size(), 1U);
  EXPECT_EQ(sets[0].kind, CoefficientKind::gyro_triad);
  EXPECT_EQ(sets[0].axes[1].triad.k[2], 3.0e-5);

  const std::string two = triad("        k: [1.0e-5, 2.0e-5]\n");
  expect_input_error(
      write_text("two.yaml", two),
      std::to_string(line_of(two, "        k: [1.0e-5, 2.0e-5]")) + ":sets[0].axes[1].k",
      "expected three numbers");
  const std::string cubic = triad("        k: [1.0e-5, 2.0e-5, 3.0e-5]\n        points: 4\n");
  expect_input_error(write_text("cubic.yaml", cubic),
                     std::to_string(line_of(cubic, "        points")) + ":sets[0].axes[1].points",
                     "unknown key");
  const std::string none = triad("");
  expect_input_error(write_text("none.yaml", none),
                     std::to_string(line_of(none, "      - axis: y")) + ":sets[0].axes[1].k",
                     "missing key");

  const std::string infinite = triad("        k: [1.0e-5, .inf, 3.0e-5]\n");
  expect_input_error(
      write_text("infinite.yaml", infinite),
      std::to_string(line_of(infinite, "        k: [1.0e-5, .inf")) + ":sets[0].axes[1].k[1]",
      "is not a number");
}

// What no fit makes is refused on import (and by the store), naming the set's line and the
// value: a singular or absurd triad, a negative sigma or residual, an empty or reversed range,
// too few points, a serial that is none, no sets at all, and a kind or key its version lacks.
TEST_F(CoefficientsFile, RefusesSetsNoFitMakes) {
  const std::string good = yaml_text();
  const auto changed = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  const int set_line = line_of(good, "  - imu_serial");
  const std::vector<std::pair<std::string, std::string>> cubic_cases{
      {changed("x_max_c: 60", "x_max_c: -40"), "axis x: range -40..-40 is empty or reversed"},
      {changed("x_max_c: 60", "x_max_c: -50"), "axis x: range -40..-50 is empty or reversed"},
      {changed("rms_residual_mps2: 1.0e-5", "rms_residual_mps2: -1.0e-5"),
       "axis x: rms_residual -1e-05 is negative"},
      {changed("points: 100", "points: 3"), "axis x: 3 points; a cubic fit takes at least four"}};
  for (const auto& [text, reason] : cubic_cases) {
    SCOPED_TRACE(reason);
    expect_input_error(write_text("bad.yaml", text), std::to_string(set_line) + ":sets[0]",
                       "temperature coefficients of IMU 'IMU-7': " + reason);
  }
  expect_input_error(write_text("serial.yaml", changed("\"IMU-7\"", "\"IMU\\e[31m\"")),
                     std::to_string(set_line) + ":sets[0].imu_serial", "is not a serial number");
  expect_input_error(write_text("empty-serial.yaml", changed("\"IMU-7\"", "\"\"")),
                     std::to_string(set_line) + ":sets[0].imu_serial", "is not a serial number");
  expect_input_error(
      write_text("no-sets.yaml", "format: bench-coefficients\nversion: 3\nsets: []\n"), "3:sets",
      "holds no sets");
  // The air domain came with version 2, the triads with version 3.
  expect_input_error(
      write_text("air.yaml",
                 changed("    source:", "    air_min_c: 0\n    air_max_c: 20\n    source:")),
      std::to_string(set_line + 2) + ":sets[0].air_min_c", "the air domain came with version 2");

  const auto triad = [](const std::string& version, const std::string& x_line,
                        const std::string& sigma) {
    std::string text = "format: bench-coefficients\nversion: " + version +
                       "\nsets:\n  - imu_serial: \"IMU-7\"\n"
                       "    kind: accelerometer-triad\n    source: \"\"\n    axes:\n";
    for (const std::string axis : {"x", "y", "z"}) {
      text += "      - axis: " + axis + "\n";
      text += axis == "x" ? x_line : "        k: [1.0e-5, 2.0e-5, 3.0e-5]\n";
      text += "        bias: 1.0e-4\n        bias_sigma: " + sigma +
              "\n        k_sigma: [1.0e-7, 1.0e-7, 1.0e-7]\n        rms_residual: 1.0e-6\n"
              "        max_residual: 2.0e-6\n";
    }
    return text;
  };
  const std::string k = "        k: [1.0e-5, 2.0e-5, 3.0e-5]\n";
  EXPECT_EQ(
      procedures::import_coefficients(write_text("triad.yaml", triad("3", k, "1.0e-9"))).size(),
      1U);
  // k_xx = -1 makes I + k singular: every compensated alignment would be an ERROR.
  expect_input_error(write_text("singular.yaml", triad("3", "        k: [-1, 0, 0]\n", "1.0e-9")),
                     "4:sets[0]",
                     "axis x: k -1 is outside +-0.1 (no triad's; I + k could be singular)");
  expect_input_error(write_text("sigma.yaml", triad("3", k, "-1.0e-9")), "4:sets[0]",
                     "axis x: bias_sigma -1e-09 is negative");
  for (const std::string version : {"1", "2"}) {
    expect_input_error(
        write_text("old.yaml", triad(version, k, "1.0e-9")), "5:sets[0].kind",
        "accelerometer-triad sets came with version 3; this file is version " + version);
  }

  // The store refuses the same, and so does an export.
  CoefficientSet singular = make_set("IMU-7", CoefficientKind::gyro_triad, 0, 1.0);
  singular.axes[1].triad.k[1] = -1.0;
  Store store(file_);
  EXPECT_THROW(store.add_coefficients(singular), std::invalid_argument);
  EXPECT_THROW(procedures::export_coefficients({singular}, dir_ / "out.yaml"),
               std::invalid_argument);
  EXPECT_FALSE(store.latest_coefficients("IMU-7", CoefficientKind::gyro_triad));
}

// A valid JSON file, with `extra` (a member) added to axis y and key `drop` left out of it.
std::string json_text(const std::string& extra = "", const std::string& drop = "") {
  std::string axes;
  for (const std::string axis : {"x", "y", "z"}) {
    std::string members = "\"axis\": \"" + axis + "\"";
    for (const auto& [key, value] :
         std::vector<std::pair<std::string, std::string>>{{"k", "[1.5e-3, -2.25e-5, 3.0e-7, 4]"},
                                                          {"x_min_c", "-40"},
                                                          {"x_max_c", "60"},
                                                          {"rms_residual_mps2", "1.0e-5"},
                                                          {"max_residual_mps2", "3.0e-5"},
                                                          {"points", "100"}}) {
      if (axis != "y" || key != drop)
        members.append(", \"").append(key).append("\": ").append(value);
    }
    if (axis == "y") members += extra;
    axes += (axes.empty() ? "" : ",\n") + std::string("{") + members + "}";
  }
  return "{\"format\": \"bench-coefficients\", \"version\": 1, \"sets\": [\n"
         "{\"imu_serial\": \"IMU-7\", \"kind\": \"slope\", \"source\": \"\", \"axes\": [\n" +
         axes + "]}]}\n";
}

// JSON is read as YAML's flow style by the one reader of both: its errors name the line and the
// key path as a YAML file's do (json_text() puts axis x on line 3, y on line 4).
TEST_F(CoefficientsFile, JsonErrorsNameFileLineAndKey) {
  const fs::path good = write_text("good.json", json_text());
  EXPECT_EQ(procedures::import_coefficients(good).size(), 1U);

  expect_input_error(write_text("unknown.json", json_text(", \"offset\": 1")),
                     "4:sets[0].axes[1].offset", "unknown key");
  expect_input_error(write_text("missing.json", json_text("", "x_max_c")),
                     "4:sets[0].axes[1].x_max_c", "missing key");
  std::string not_number = json_text();
  not_number.replace(not_number.find("3.0e-7"), 6, "\"three\"");
  expect_input_error(write_text("not_number.json", not_number), "3:sets[0].axes[0].k[2]",
                     "'three' is not a number");
  expect_input_error(write_text("syntax.json", "{\"format\": "), "1", "");
  // A key given twice, which a JSON parser would take the last of, is refused.
  std::string twice = json_text();
  twice.replace(twice.find("\"version\": 1"), 12, "\"version\": 1, \"version\": 2");
  expect_input_error(write_text("twice.json", twice), "1:version", "key given twice");
}

// A coefficient file saved by an editor in Latin-1, as YAML or JSON: refused with its line and
// the byte's offset, and no message quotes the byte (the JSON parser's would have).
TEST_F(CoefficientsFile, RefusesBytesThatAreNotUtf8WithLineAndOffset) {
  std::string yaml = yaml_text();
  yaml.replace(yaml.find("step cal"), 8, "\xE9tape cal");
  expect_input_error(write_text("latin1.yaml", yaml),
                     "line " + std::to_string(line_of(yaml, "    source")),
                     "invalid UTF-8 byte 0xe9 at byte offset " + std::to_string(yaml.find('\xE9')));
  std::string json = json_text();
  json.replace(json.find("\"source\": \"\""), 12, "\"source\": \"\xE9\"");
  expect_input_error(write_text("latin1.json", json), "line 2",
                     "invalid UTF-8 byte 0xe9 at byte offset " + std::to_string(json.find('\xE9')));
}

// ---------------------------------------------------------------------------------------------
// Records

TEST(Records, NamesReadBackAsTheSameValue) {
  for (const Outcome outcome : {Outcome::pass, Outcome::fail, Outcome::error, Outcome::aborted}) {
    EXPECT_EQ(procedures::from_name<Outcome>(procedures::to_string(outcome)), outcome);
  }
  EXPECT_STREQ(procedures::to_string(Outcome::aborted), "ABORTED");
  EXPECT_FALSE(procedures::from_name<Outcome>("pass").has_value());
  EXPECT_STREQ(procedures::to_string(Start::cold), "cold");
  EXPECT_STREQ(procedures::to_string(CompensationSet::temperature_slope), "temperature+slope");
  EXPECT_STREQ(procedures::to_string(CoefficientKind::slope), "slope");
  EXPECT_STREQ(procedures::to_string(CampaignState::aborted), "aborted");
}

TEST(Records, StepKindAndNameOfEveryStep) {
  procedures::TemperatureCalibrationStep calibration;
  calibration.name = "cal";
  const procedures::Step step = calibration;
  EXPECT_STREQ(procedures::step_kind(step), "calibrate-temperature");
  EXPECT_EQ(procedures::step_name(step), "cal");
  EXPECT_STREQ(procedures::step_kind(procedures::SoakStep{}), "soak");
  EXPECT_STREQ(procedures::step_kind(procedures::AlignStep{}), "align");
  EXPECT_STREQ(procedures::step_kind(procedures::SeriesStep{}), "series");
  EXPECT_STREQ(procedures::step_kind(procedures::SlopeCalibrationStep{}), "calibrate-slope");
}

TEST(Records, CompensationTakesEachCubicByItsAxis) {
  const CoefficientSet slope = make_set("IMU-1", CoefficientKind::slope, 0, 1.0, true);
  const alignment::ImuCompensation c = procedures::to_compensation(std::nullopt, slope);
  EXPECT_FALSE(c.temperature.has_value());
  ASSERT_TRUE(c.slope.has_value());
  for (const AxisCoefficients& axis : slope.axes) {
    EXPECT_TRUE(same_bits(c.slope->axes[axis.axis].x_max, axis.cubic.x_max)) << axis.axis;
    EXPECT_TRUE(same_bits(c.slope->ambient_k[axis.axis][0], axis.ambient_k[0])) << axis.axis;
  }
  EXPECT_TRUE(same_bits(c.slope->thermal.off_tau_s, slope.thermal.off_tau_s));
  // A slope set of the former argument (the rise above the chamber air) is not applied.
  CoefficientSet former = slope;
  former.thermal = {};
  EXPECT_FALSE(procedures::to_compensation(std::nullopt, former).slope.has_value());
  EXPECT_THROW(procedures::warmup_compensation(former), std::invalid_argument);
  EXPECT_THROW(procedures::to_compensation(slope, std::nullopt), std::invalid_argument);
  CoefficientSet two_axes = slope;
  two_axes.axes.pop_back();
  EXPECT_THROW(procedures::to_compensation(std::nullopt, two_axes), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The fixture: a store written by the code before the store module (tests/procedures/fixtures/)

// The fresh schema has exactly the columns of the record tables (name, type, NOT NULL), plus
// the keys the store binds apart: the released migrations and the tables say the same.
TEST_F(StoreTest, SchemaHasTheColumnsOfEveryRecordTable) {
  { const Store store(file_); }
  Sqlite db(file_);
  const auto check = [&](const auto& table) {
    SCOPED_TRACE(table.name);
    std::size_t keys_found = 0;
    for (const char* key : table.keys) {
      keys_found += db.text(std::string("SELECT count(*) FROM pragma_table_info('") + table.name +
                            "') WHERE name = '" + key + "'") == "1";
    }
    EXPECT_EQ(keys_found, table.keys.size());
    for (const auto& c : table.columns) {
      const std::string declaration = c.declaration;
      const std::string type = declaration.substr(0, declaration.find(' '));
      const bool not_null = declaration.find("NOT NULL") != std::string::npos;
      EXPECT_EQ(db.text(std::string("SELECT type || ',' || \"notnull\" FROM pragma_table_info('") +
                        table.name + "') WHERE name = '" + c.name + "'"),
                type + "," + (not_null ? "1" : "0"))
          << c.name;
    }
  };
  check(procedures::store::campaigns_table);
  check(procedures::store::steps_table);
  check(procedures::store::trials_table);
  check(procedures::store::alignments_table);
  check(procedures::store::calibration_points_table);
  check(procedures::store::coefficient_sets_table);
  check(procedures::store::coefficients_table);
  check(procedures::store::events_table);
  check(procedures::store::monitor_table);
}

// The fixture, migrated, has the schema of a fresh store to the letter: the migrations' SQL is
// what the released builds ran, and a migrated store is no different from a new one.
TEST_F(StoreTest, MigratedFixtureHasTheSchemaOfAFreshStore) {
  const fs::path fixture = dir_ / "fixture.sqlite";
  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "tests/procedures/fixtures/store-v4.sqlite", fixture);
  { const Store migrated(fixture); }
  { const Store fresh(file_); }
  const std::string schema =
      "SELECT group_concat(type || ' ' || name || ': ' || ifnull(sql, ''), char(10)) "
      "FROM (SELECT * FROM sqlite_master ORDER BY type, name)";
  EXPECT_EQ(Sqlite(fixture).text(schema), Sqlite(file_).text(schema));
}

TEST_F(StoreTest, OpensTheVersion4FixtureAndReadsEveryRecordBack) {
  fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "tests/procedures/fixtures/store-v4.sqlite", file_);
  const Store store(file_);
  EXPECT_EQ(Sqlite(file_).text("PRAGMA user_version"), std::to_string(Store::schema_version()));
  Sqlite raw(file_);
  // A stored double as SQLite holds it: what the record must hold, bit for bit.
  const auto stored = [&](const std::string& sql) { return raw.real(sql); };
  const std::vector<CampaignRecord> campaigns = store.campaigns();
  ASSERT_EQ(campaigns.size(), 1U);
  const CampaignRecord& c = campaigns[0];
  EXPECT_EQ(c.name, "store-fixture");
  EXPECT_EQ(c.imu_serial, "SIM-0001");
  EXPECT_EQ(c.state, CampaignState::complete);
  EXPECT_EQ(c.bench_file, "configs/bench.sim.yaml");
  EXPECT_EQ(c.text, raw.text("SELECT text FROM campaigns"));
  EXPECT_EQ(c.bench_duration_s, stored("SELECT bench_duration_s FROM campaigns"));
  // Version 4 recorded no software version: the migration's column is NULL, read as empty.
  EXPECT_EQ(raw.text("SELECT typeof(software_version) FROM campaigns"), "null");
  EXPECT_EQ(c.software_version, "");

  const std::vector<StepRecord> steps = store.steps(c.id);
  ASSERT_EQ(steps.size(), 4U);
  EXPECT_EQ(steps[0].kind, "calibrate-temperature");
  EXPECT_EQ(steps[1].kind, "calibrate-slope");
  EXPECT_EQ(steps[2].name, "cold");
  EXPECT_EQ(steps[3].name, "warm");
  for (const StepRecord& s : steps)
    EXPECT_TRUE(s.done) << s.name;

  const std::vector<TrialRecord> trials = store.trials(c.id);
  ASSERT_EQ(trials.size(), 4U);
  const std::array<Start, 4> starts{Start::cold, Start::cold, Start::warm, Start::warm};
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const TrialRecord& t = trials[i];
    const std::string row = " FROM trials WHERE id = " + std::to_string(i + 1);
    EXPECT_EQ(t.start, starts[i]);
    EXPECT_EQ(t.outcome, Outcome::pass);
    EXPECT_EQ(t.recording, raw.text("SELECT recording" + row));
    EXPECT_EQ(t.samples, std::stoull(raw.text("SELECT samples" + row)));
    EXPECT_EQ(t.truth_heading_deg, stored("SELECT truth_heading_deg" + row));
    EXPECT_EQ(t.start_temp_c, stored("SELECT start_temp_c" + row));
    EXPECT_EQ(t.bench_start_s, stored("SELECT bench_start_s" + row));
    ASSERT_EQ(t.alignments.size(), 3U);
    for (std::size_t a = 0; a < 3; ++a) {
      const std::string alignment = " FROM alignments WHERE trial_id = " + std::to_string(i + 1) +
                                    " AND alignment_index = " + std::to_string(a);
      EXPECT_EQ(to_string(t.alignments[a].compensation),
                raw.text("SELECT compensation" + alignment));
      EXPECT_EQ(t.alignments[a].outcome, Outcome::pass);
      EXPECT_EQ(t.alignments[a].heading_error_deg, stored("SELECT heading_error_deg" + alignment));
      EXPECT_EQ(t.alignments[a].slope_indicator_sigma_deg,
                stored("SELECT slope_indicator_sigma_deg" + alignment));
    }
  }

  const std::vector<CoefficientSet> sets = store.campaign_coefficients(c.id);
  ASSERT_EQ(sets.size(), 2U);
  EXPECT_EQ(sets[0].kind, CoefficientKind::temperature);
  EXPECT_EQ(sets[1].kind, CoefficientKind::slope);
  EXPECT_EQ(sets[1].source, "step slope");
  ASSERT_EQ(sets[1].axes.size(), 3U);
  EXPECT_EQ(sets[1].axes[2].cubic.k[3], stored("SELECT k3 FROM coefficients WHERE set_id = 2 "
                                               "AND axis = 2"));
  EXPECT_EQ(sets[1].air_min_c, stored("SELECT air_min_c FROM coefficient_sets WHERE id = 2"));

  std::size_t points = store.calibration_points(c.id, 0).size();
  points += store.calibration_points(c.id, 1).size();
  EXPECT_EQ(std::to_string(points), raw.text("SELECT count(*) FROM calibration_points"));
  EXPECT_EQ(std::to_string(store.events(c.id).size()), raw.text("SELECT count(*) FROM events"));
  const std::vector<procedures::MonitorRecord> monitor = store.monitor(c.id);
  EXPECT_EQ(std::to_string(monitor.size()), raw.text("SELECT count(*) FROM monitor"));
  EXPECT_EQ(monitor.back().imu_temp_c,
            stored("SELECT imu_temp_c FROM monitor ORDER BY rowid DESC LIMIT 1"));
}

}  // namespace
