#include "procedures/store.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <concepts>
#include <cstdio>
#include <ctime>
#include <initializer_list>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <sqlite3.h>
#include <yaml-cpp/yaml.h>

#include "devices/atomic_file.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Schema (docs/store.md)

// PRAGMA application_id of a bench store ("BNCH"), set by migration 1: it tells a store from
// any other SQLite file, which must never be migrated into one.
constexpr std::int64_t bench_application_id = 0x424E4348;

// Migration i takes PRAGMA user_version from i to i + 1. A released migration is never edited:
// a schema change is a new script appended here.
//
// Tables are STRICT, so a column holds only its declared type. Doubles are in ANY columns:
// SQLite writes an integral value of a REAL column as an integer, which turns -0.0 into 0,
// whereas ANY keeps the 8 bytes of sqlite3_bind_double as they were bound.
constexpr std::array<const char*, 4> migrations{R"sql(
PRAGMA application_id = 1112425288;

CREATE TABLE campaigns (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL,
  file TEXT NOT NULL,
  text TEXT NOT NULL,
  bench_file TEXT NOT NULL,
  imu_serial TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('running', 'complete', 'error', 'aborted')),
  message TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  bench_duration_s ANY,
  wall_duration_s ANY
) STRICT;
CREATE INDEX campaigns_by_state ON campaigns (state, bench_file);

CREATE TABLE steps (
  campaign_id INTEGER NOT NULL REFERENCES campaigns (id),
  step_index INTEGER NOT NULL CHECK (step_index >= 0),
  name TEXT NOT NULL,
  kind TEXT NOT NULL,
  total_trials INTEGER NOT NULL CHECK (total_trials >= 0),
  done_trials INTEGER NOT NULL DEFAULT 0 CHECK (done_trials >= 0),
  done INTEGER NOT NULL DEFAULT 0 CHECK (done IN (0, 1)),
  PRIMARY KEY (campaign_id, step_index)
) STRICT;

CREATE TABLE trials (
  id INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL,
  step_index INTEGER NOT NULL,
  trial_index INTEGER NOT NULL CHECK (trial_index >= 0),
  step_name TEXT NOT NULL,
  start TEXT NOT NULL CHECK (start IN ('cold', 'warm')),
  outcome TEXT NOT NULL CHECK (outcome IN ('PASS', 'FAIL', 'ERROR', 'ABORTED')),
  message TEXT NOT NULL,
  outer_deg ANY,
  middle_deg ANY,
  inner_deg ANY,
  truth_heading_deg ANY,
  truth_pitch_deg ANY,
  truth_roll_deg ANY,
  power_on_temp_c ANY,
  start_temp_c ANY,
  end_temp_c ANY,
  chamber_temp_c ANY,
  samples INTEGER NOT NULL CHECK (samples >= 0),
  lost_samples INTEGER NOT NULL CHECK (lost_samples >= 0),
  crc_errors INTEGER NOT NULL CHECK (crc_errors >= 0),
  malformed_frames INTEGER NOT NULL CHECK (malformed_frames >= 0),
  recording TEXT NOT NULL,
  bench_start_s ANY,
  UNIQUE (campaign_id, step_index, trial_index),
  FOREIGN KEY (campaign_id, step_index) REFERENCES steps (campaign_id, step_index)
) STRICT;

CREATE TABLE alignments (
  trial_id INTEGER NOT NULL REFERENCES trials (id),
  alignment_index INTEGER NOT NULL CHECK (alignment_index >= 0),
  compensation TEXT NOT NULL
    CHECK (compensation IN ('none', 'temperature', 'temperature+slope')),
  outcome TEXT NOT NULL CHECK (outcome IN ('PASS', 'FAIL', 'ERROR', 'ABORTED')),
  message TEXT NOT NULL,
  heading_deg ANY,
  pitch_deg ANY,
  roll_deg ANY,
  heading_sigma_deg ANY,
  pitch_sigma_deg ANY,
  roll_sigma_deg ANY,
  heading_error_deg ANY,
  pitch_error_deg ANY,
  roll_error_deg ANY,
  slope_indicator_deg ANY,
  PRIMARY KEY (trial_id, alignment_index)
) STRICT;

CREATE TABLE calibration_records (
  campaign_id INTEGER NOT NULL,
  step_index INTEGER NOT NULL,
  record INTEGER NOT NULL CHECK (record >= 0),
  PRIMARY KEY (campaign_id, step_index, record),
  FOREIGN KEY (campaign_id, step_index) REFERENCES steps (campaign_id, step_index)
) STRICT;

CREATE TABLE calibration_points (
  campaign_id INTEGER NOT NULL,
  step_index INTEGER NOT NULL,
  record INTEGER NOT NULL,
  point_index INTEGER NOT NULL CHECK (point_index >= 0),
  argument_c ANY,
  bias_x_mps2 ANY,
  bias_y_mps2 ANY,
  bias_z_mps2 ANY,
  samples INTEGER NOT NULL CHECK (samples >= 0),
  PRIMARY KEY (campaign_id, step_index, record, point_index),
  FOREIGN KEY (campaign_id, step_index, record)
    REFERENCES calibration_records (campaign_id, step_index, record)
) STRICT;

CREATE TABLE coefficient_sets (
  id INTEGER PRIMARY KEY,
  imu_serial TEXT NOT NULL,
  kind TEXT NOT NULL CHECK (kind IN ('temperature', 'slope')),
  campaign_id INTEGER REFERENCES campaigns (id),
  source TEXT NOT NULL,
  created_utc TEXT NOT NULL
) STRICT;
CREATE INDEX coefficient_sets_by_imu ON coefficient_sets (imu_serial, kind, id);
CREATE INDEX coefficient_sets_by_campaign ON coefficient_sets (campaign_id, id);

CREATE TABLE coefficients (
  set_id INTEGER NOT NULL REFERENCES coefficient_sets (id),
  axis INTEGER NOT NULL CHECK (axis BETWEEN 0 AND 2),
  k0 ANY,
  k1 ANY,
  k2 ANY,
  k3 ANY,
  x_min_c ANY,
  x_max_c ANY,
  rms_residual_mps2 ANY,
  max_residual_mps2 ANY,
  points INTEGER NOT NULL CHECK (points >= 0),
  PRIMARY KEY (set_id, axis)
) STRICT;

CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL REFERENCES campaigns (id),
  wall_utc TEXT NOT NULL,
  bench_time_s ANY,
  kind TEXT NOT NULL,
  message TEXT NOT NULL
) STRICT;
CREATE INDEX events_by_campaign ON events (campaign_id, id);
)sql",
                                                R"sql(
CREATE TABLE monitor (
  campaign_id INTEGER NOT NULL REFERENCES campaigns (id),
  step_index INTEGER NOT NULL CHECK (step_index >= 0),
  bench_time_s ANY,
  chamber_air_c ANY,
  imu_temp_c ANY,
  accel_error_x_mps2 ANY,
  accel_error_y_mps2 ANY,
  accel_error_z_mps2 ANY,
  samples INTEGER NOT NULL CHECK (samples >= 0),
  outer_deg ANY,
  middle_deg ANY,
  inner_deg ANY
) STRICT;
CREATE INDEX monitor_by_campaign ON monitor (campaign_id, bench_time_s);
)sql",
                                                R"sql(
CREATE TABLE queue (
  id INTEGER PRIMARY KEY,
  file TEXT NOT NULL,
  text TEXT NOT NULL,
  name TEXT NOT NULL,
  submitted_utc TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'finished')),
  campaign_id INTEGER REFERENCES campaigns (id),
  message TEXT NOT NULL
) STRICT;
)sql",
                                                R"sql(
-- Restart starts: the trials table is rebuilt for its CHECK (SQLite's documented way, with
-- foreign keys off: migrate()).
CREATE TABLE trials_v4 (
  id INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL,
  step_index INTEGER NOT NULL,
  trial_index INTEGER NOT NULL CHECK (trial_index >= 0),
  step_name TEXT NOT NULL,
  start TEXT NOT NULL CHECK (start IN ('cold', 'warm', 'restart')),
  outcome TEXT NOT NULL CHECK (outcome IN ('PASS', 'FAIL', 'ERROR', 'ABORTED')),
  message TEXT NOT NULL,
  outer_deg ANY,
  middle_deg ANY,
  inner_deg ANY,
  truth_heading_deg ANY,
  truth_pitch_deg ANY,
  truth_roll_deg ANY,
  power_on_temp_c ANY,
  start_temp_c ANY,
  end_temp_c ANY,
  chamber_temp_c ANY,
  samples INTEGER NOT NULL CHECK (samples >= 0),
  lost_samples INTEGER NOT NULL CHECK (lost_samples >= 0),
  crc_errors INTEGER NOT NULL CHECK (crc_errors >= 0),
  malformed_frames INTEGER NOT NULL CHECK (malformed_frames >= 0),
  recording TEXT NOT NULL,
  bench_start_s ANY,
  UNIQUE (campaign_id, step_index, trial_index),
  FOREIGN KEY (campaign_id, step_index) REFERENCES steps (campaign_id, step_index)
) STRICT;
INSERT INTO trials_v4 SELECT * FROM trials;
DROP TABLE trials;
ALTER TABLE trials_v4 RENAME TO trials;
-- The slope-bias indicator's 1-sigma and what the compensation did not apply.
ALTER TABLE alignments ADD COLUMN slope_indicator_sigma_deg ANY;
ALTER TABLE alignments ADD COLUMN note TEXT NOT NULL DEFAULT '';
-- A slope set's domain in chamber air (NULL: not known, for sets stored before).
ALTER TABLE coefficient_sets ADD COLUMN air_min_c ANY;
ALTER TABLE coefficient_sets ADD COLUMN air_max_c ANY;
)sql"};

// ---------------------------------------------------------------------------------------------
// SQLite access

// What a statement does, named whole: its verb and the table or pragma it works on ("INSERT
// INTO trials", "SELECT FROM campaigns", "PRAGMA quick_check", "COMMIT"). A message quotes
// this instead of the SQL, which a cut would leave mid-statement.
std::string statement_name(std::string_view sql) {
  std::vector<std::string_view> words;
  for (std::size_t i = 0; i < sql.size() && words.size() < 64;) {
    const std::size_t start = sql.find_first_not_of(" \n\t(,;", i);
    if (start == std::string_view::npos) break;
    const std::size_t end = std::min(sql.find_first_of(" \n\t(),;=", start), sql.size());
    words.push_back(sql.substr(start, end - start));
    i = end;
  }
  if (words.empty()) return "an empty statement";
  const auto upper = [](std::string_view w) {
    std::string u(w);
    for (char& c : u)
      c = static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c);
    return u;
  };
  const std::string verb = upper(words[0]);
  // The word after the first `keyword` (the table), if any.
  const auto after = [&](std::string_view keyword) -> std::string {
    for (std::size_t i = 1; i + 1 < words.size(); ++i) {
      if (upper(words[i]) == keyword) return std::string(words[i + 1]);
    }
    return {};
  };
  std::string object;
  if (verb == "SELECT" || verb == "DELETE") {
    object = after("FROM");
    if (!object.empty()) object = "FROM " + object;
  } else if (verb == "INSERT") {
    object = after("INTO");
    if (!object.empty()) object = "INTO " + object;
  } else if ((verb == "UPDATE" || verb == "PRAGMA") && words.size() > 1) {
    object = words[1];
  } else if (verb == "CREATE" && words.size() > 2) {
    object = upper(words[1]) + " " + std::string(words[2]);
  } else if (verb == "BEGIN" && words.size() > 1) {
    object = upper(words[1]);
  }
  return object.empty() ? verb : verb + " " + object;
}

[[noreturn]] void fail_sqlite(sqlite3* db, const fs::path& file, std::string_view sql) {
  const int code = sqlite3_errcode(db);
  // Opening any file succeeds; one that is not SQLite shows up on the first read.
  if (code == SQLITE_NOTADB) {
    throw StoreError(file.string() + ": not an SQLite database, so not a bench store", code);
  }
  throw StoreError(file.string() + ": " + sqlite3_errmsg(db) + " (in " + statement_name(sql) + ")",
                   code);
}

// For statements without parameters: transaction control, pragmas and migration scripts.
void exec(sqlite3* db, const fs::path& file, const std::string& sql) {
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) {
    fail_sqlite(db, file, sql);
  }
}

// A prepared statement. Values are only ever bound (?1, ?2, ...), never spliced into SQL.
class Statement {
 public:
  Statement(sqlite3* db, const fs::path& file, const std::string& sql) : db_(db), file_(file) {
    if (sqlite3_prepare_v2(db_, sql.c_str(), static_cast<int>(sql.size()), &stmt_, nullptr) !=
        SQLITE_OK) {
      fail_sqlite(db_, file_, sql);
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Resets the statement and binds `values` to ?1, ?2, ... in order.
  template <typename... Values>
  Statement& bind(const Values&... values) {
    sqlite3_reset(stmt_);
    [[maybe_unused]] int index = 0;
    (bind_one(++index, values), ...);
    return *this;
  }

  // Steps once: true with a row to read, false when done.
  bool next() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc != SQLITE_DONE) fail();
    return false;
  }
  // Runs a statement that returns no rows.
  void run() {
    if (next()) {
      throw std::runtime_error(file_.string() + ": unexpected row from " + statement_name(sql()));
    }
  }

  // SQLite stores a bound NaN as NULL, so NULL reads back as NaN.
  double real(int column) const {
    if (sqlite3_column_type(stmt_, column) == SQLITE_NULL) {
      return std::numeric_limits<double>::quiet_NaN();
    }
    return sqlite3_column_double(stmt_, column);
  }
  template <std::integral T>
  T integer(int column) const {
    const sqlite3_int64 value = sqlite3_column_int64(stmt_, column);
    if (!std::in_range<T>(value)) {
      throw std::runtime_error(file_.string() + ": corrupt store: " + std::to_string(value) +
                               " out of range in column " + sqlite3_column_name(stmt_, column));
    }
    return static_cast<T>(value);
  }
  bool is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::string text(int column) const {
    // The blob accessor gives the text's bytes as char without a reinterpret_cast; it must
    // come before sqlite3_column_bytes.
    const auto* data = static_cast<const char*>(sqlite3_column_blob(stmt_, column));
    const int size = sqlite3_column_bytes(stmt_, column);
    if (data == nullptr) return {};
    return {data, static_cast<std::size_t>(size)};
  }
  const fs::path& file() const { return file_; }
  std::string sql() const { return sqlite3_sql(stmt_); }

 private:
  void check(int rc) const {
    if (rc != SQLITE_OK) fail();
  }
  [[noreturn]] void fail() const { fail_sqlite(db_, file_, sql()); }

  void bind_one(int index, double value) { check(sqlite3_bind_double(stmt_, index, value)); }
  template <std::integral T>
  void bind_one(int index, T value) {
    // size_t and uint64_t counts beyond SQLite's signed 64 bits are refused, not wrapped.
    if (!std::in_range<sqlite3_int64>(value)) {
      throw std::runtime_error(file_.string() + ": " + std::to_string(value) +
                               " is out of SQLite's integer range");
    }
    check(sqlite3_bind_int64(stmt_, index, static_cast<sqlite3_int64>(value)));
  }
  void bind_one(int index, std::string_view value) {
    // A null data pointer would bind NULL instead of an empty text.
    check(sqlite3_bind_text64(stmt_, index, value.empty() ? "" : value.data(), value.size(),
                              SQLITE_TRANSIENT, SQLITE_UTF8));
  }
  template <typename T>
  void bind_one(int index, const std::optional<T>& value) {
    if (value) {
      bind_one(index, *value);
    } else {
      check(sqlite3_bind_null(stmt_, index));
    }
  }

  sqlite3* db_;
  const fs::path& file_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Reads the columns of the current row left to right.
class Row {
 public:
  explicit Row(const Statement& statement) : statement_(statement) {}
  double real() { return statement_.real(column_++); }
  template <std::integral T>
  T integer() {
    return statement_.integer<T>(column_++);
  }
  std::string text() { return statement_.text(column_++); }
  bool is_null() const { return statement_.is_null(column_); }
  void skip() { ++column_; }

 private:
  const Statement& statement_;
  int column_ = 0;
};

// One transaction. A write one is BEGIN IMMEDIATE: it takes the write lock first, so a busy
// store fails before anything changes, never at COMMIT. A read one gives its statements one
// snapshot. Anything not committed is rolled back when it goes out of scope.
class Transaction {
 public:
  enum class Kind { read, write };

  Transaction(sqlite3* db, const fs::path& file, Kind kind) : db_(db), file_(file) {
    exec(db_, file_, kind == Kind::write ? "BEGIN IMMEDIATE" : "BEGIN");
  }
  ~Transaction() {
    // SQLite may have rolled back already (I/O error, full disk): a failing ROLLBACK is fine.
    if (open_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  void commit() {
    exec(db_, file_, "COMMIT");
    open_ = false;
  }

 private:
  sqlite3* db_;
  const fs::path& file_;
  bool open_ = true;
};

// ISO 8601 UTC with milliseconds, "2026-12-13T08:29:22.123Z": when a row was written, for
// people. The bench's own time, which may be simulated, is in the *_s columns.
std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch());
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  std::array<char, 32> text{};
  const std::size_t length = std::strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%S", &utc);
  std::snprintf(text.data() + length, text.size() - length, ".%03dZ",
                static_cast<int>(ms.count() % 1000));
  return text.data();
}

// ---------------------------------------------------------------------------------------------
// Enumerations as the store and the coefficient files spell them

constexpr std::array campaign_states{CampaignState::running, CampaignState::complete,
                                     CampaignState::error, CampaignState::aborted};
constexpr std::array starts{Start::cold, Start::warm, Start::restart};
constexpr std::array outcomes{Outcome::pass, Outcome::fail, Outcome::error, Outcome::aborted};
constexpr std::array compensation_sets{CompensationSet::none, CompensationSet::temperature,
                                       CompensationSet::temperature_slope};
constexpr std::array coefficient_kinds{CoefficientKind::temperature, CoefficientKind::slope};
constexpr std::array<const char*, 3> axis_names{"x", "y", "z"};

template <typename Enum, std::size_t n>
std::optional<Enum> enum_from(std::string_view text, const std::array<Enum, n>& values) {
  for (const Enum value : values) {
    if (text == to_string(value)) return value;
  }
  return std::nullopt;
}

// A stored name; the schema's CHECKs allow only known ones, so another is corruption.
template <typename Enum, std::size_t n>
Enum stored_enum(Row& row, const std::array<Enum, n>& values, const fs::path& file) {
  const std::string text = row.text();
  const std::optional<Enum> value = enum_from(text, values);
  if (!value) {
    throw std::runtime_error(file.string() + ": corrupt store: unknown name '" + text + "'");
  }
  return *value;
}

// A coefficient set must give each axis once and only finite numbers: a missing axis would
// leave an accelerometer uncompensated, and a NaN would compensate it with garbage.
void check_coefficients(const CoefficientSet& set) {
  const std::string what =
      std::string(to_string(set.kind)) + " coefficients of IMU '" + set.imu_serial + "'";
  std::array<bool, 3> seen{};
  for (const AxisCoefficients& axis : set.axes) {
    if (axis.axis >= seen.size() || seen[axis.axis]) {
      throw std::invalid_argument(what + ": axis " + std::to_string(axis.axis) +
                                  " is out of range 0..2 or repeated");
    }
    seen[axis.axis] = true;
    const alignment::Cubic& c = axis.cubic;
    for (const double value :
         {c.k[0], c.k[1], c.k[2], c.k[3], c.x_min, c.x_max, c.rms_residual, c.max_residual}) {
      if (!std::isfinite(value)) {
        throw std::invalid_argument(what + ": a value of axis " + axis_names[axis.axis] +
                                    " is not finite");
      }
    }
  }
  if (set.axes.size() != seen.size()) {
    throw std::invalid_argument(what + ": " + std::to_string(set.axes.size()) +
                                " axes instead of three");
  }
}

// ---------------------------------------------------------------------------------------------
// Opening and migrating

void configure(sqlite3* db, const fs::path& file) {
  {
    // WAL: readers never block the writer, and a commit is one append to the log.
    Statement journal(db, file, "PRAGMA journal_mode = WAL");
    const std::string mode = journal.next() ? journal.text(0) : "";
    if (mode != "wal") {
      throw std::runtime_error(file.string() + ": cannot use WAL mode (journal mode '" + mode +
                               "')");
    }
  }
  // FULL syncs the log at every commit: with NORMAL a power cut may lose the last commits.
  exec(db, file, "PRAGMA synchronous = FULL");
  exec(db, file, "PRAGMA foreign_keys = ON");
}

// The store's schema version, after refusing a file that is not a store or is newer.
int checked_version(sqlite3* db, const fs::path& file) {
  Statement query(db, file,
                  "SELECT (SELECT application_id FROM pragma_application_id), "
                  "(SELECT user_version FROM pragma_user_version), "
                  "(SELECT count(*) FROM sqlite_master)");
  query.next();
  Row row(query);
  const auto application_id = row.integer<std::int64_t>();
  const auto version = row.integer<int>();
  const auto objects = row.integer<std::int64_t>();
  const bool empty = version == 0 && objects == 0;
  if (!empty && application_id != bench_application_id) {
    throw std::runtime_error(file.string() +
                             ": an SQLite database, but not a bench store (application_id " +
                             std::to_string(application_id) + ")");
  }
  if (version > Store::schema_version()) {
    throw std::runtime_error(file.string() + ": store schema version " + std::to_string(version) +
                             " is newer than this build's version " +
                             std::to_string(Store::schema_version()));
  }
  return version;
}

// Runs the migrations after `version`, each in its own transaction. A migration may rebuild a
// table (SQLite's procedure, lang_altertable "other kinds of table schema changes"): foreign
// keys are off while it runs, and it commits only if none is broken.
void migrate(sqlite3* db, const fs::path& file, int version) {
  if (version == Store::schema_version()) return;
  exec(db, file, "PRAGMA foreign_keys = OFF");
  // Back on however the migrations end (a failed one leaves the store as it was).
  struct ForeignKeysOn {
    sqlite3* db;
    ~ForeignKeysOn() { sqlite3_exec(db, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr); }
  } on{db};
  while (version < Store::schema_version()) {
    Transaction transaction(db, file, Transaction::Kind::write);
    // Another process may have migrated since the check: look again under the write lock.
    version = checked_version(db, file);
    if (version == Store::schema_version()) break;
    exec(db, file, migrations[static_cast<std::size_t>(version)]);
    Statement broken(db, file, "PRAGMA foreign_key_check");
    if (broken.next()) {
      throw std::runtime_error(file.string() + ": migration to version " +
                               std::to_string(version + 1) + " would break a reference of table " +
                               broken.text(0));
    }
    // PRAGMA takes no bound parameters; the number is this build's own constant.
    exec(db, file, "PRAGMA user_version = " + std::to_string(version + 1));
    transaction.commit();
    ++version;
  }
}

// ---------------------------------------------------------------------------------------------
// Rows to records

const std::string select_campaign =
    "SELECT id, name, file, text, bench_file, imu_serial, state, message, created_utc, "
    "bench_duration_s, wall_duration_s FROM campaigns";

CampaignRecord read_campaign(const Statement& statement) {
  Row row(statement);
  CampaignRecord c;
  c.id = row.integer<std::int64_t>();
  c.name = row.text();
  c.file = row.text();
  c.text = row.text();
  c.bench_file = row.text();
  c.imu_serial = row.text();
  c.state = stored_enum(row, campaign_states, statement.file());
  c.message = row.text();
  c.created_utc = row.text();
  c.bench_duration_s = row.real();
  c.wall_duration_s = row.real();
  return c;
}

std::vector<CampaignRecord> read_campaigns(Statement& statement) {
  std::vector<CampaignRecord> out;
  while (statement.next())
    out.push_back(read_campaign(statement));
  return out;
}

std::vector<AxisCoefficients> read_axes(sqlite3* db, const fs::path& file, std::int64_t set_id) {
  Statement select(db, file,
                   "SELECT axis, k0, k1, k2, k3, x_min_c, x_max_c, rms_residual_mps2, "
                   "max_residual_mps2, points FROM coefficients WHERE set_id = ?1 ORDER BY axis");
  select.bind(set_id);
  std::vector<AxisCoefficients> axes;
  while (select.next()) {
    Row row(select);
    AxisCoefficients a;
    a.axis = row.integer<std::size_t>();
    for (double& k : a.cubic.k)
      k = row.real();
    a.cubic.x_min = row.real();
    a.cubic.x_max = row.real();
    a.cubic.rms_residual = row.real();
    a.cubic.max_residual = row.real();
    a.cubic.points = row.integer<std::size_t>();
    axes.push_back(a);
  }
  return axes;
}

const std::string select_coefficient_set =
    "SELECT id, imu_serial, kind, campaign_id, source, air_min_c, air_max_c FROM coefficient_sets";

// Reads the set of the current row and its axes (call inside a read transaction).
CoefficientSet read_coefficient_set(sqlite3* db, const Statement& statement) {
  Row row(statement);
  CoefficientSet set;
  const auto id = row.integer<std::int64_t>();
  set.imu_serial = row.text();
  set.kind = stored_enum(row, coefficient_kinds, statement.file());
  // An imported set belongs to no campaign: NULL in the store, 0 in the record.
  if (row.is_null()) {
    row.skip();
  } else {
    set.campaign_id = row.integer<std::int64_t>();
  }
  set.source = row.text();
  set.air_min_c = row.real();
  set.air_max_c = row.real();
  set.axes = read_axes(db, statement.file(), id);
  return set;
}

// ---------------------------------------------------------------------------------------------
// Coefficient files (docs/store.md)

constexpr std::string_view coefficients_format = "bench-coefficients";
// Version 2 adds a slope set's air domain (air_min_c, air_max_c); version 1 files still read.
constexpr int coefficients_version = 2;

enum class FileType { yaml, json };

std::optional<FileType> file_type(const fs::path& file) {
  const std::string extension = file.extension().string();
  if (extension == ".yaml" || extension == ".yml") return FileType::yaml;
  if (extension == ".json") return FileType::json;
  return std::nullopt;
}

// 17 significant digits are enough to give back every double exactly.
std::string exact_text(double value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                    std::chars_format::general, 17);
  return std::string(buffer.data(), result.ptr);
}

std::string yaml_text(const std::vector<CoefficientSet>& sets) {
  YAML::Emitter out;
  out << YAML::Comment("Accelerometer coefficients of the bench (docs/store.md)");
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << std::string(coefficients_format);
  out << YAML::Key << "version" << YAML::Value << coefficients_version;
  out << YAML::Key << "sets" << YAML::Value << YAML::BeginSeq;
  for (const CoefficientSet& set : sets) {
    out << YAML::BeginMap;
    // Quoted: a serial such as 0012 or null must come back as the same text.
    out << YAML::Key << "imu_serial" << YAML::Value << YAML::DoubleQuoted << set.imu_serial;
    out << YAML::Key << "kind" << YAML::Value << to_string(set.kind);
    out << YAML::Key << "source" << YAML::Value << YAML::DoubleQuoted << set.source;
    if (!std::isnan(set.air_min_c)) {
      out << YAML::Key << "air_min_c" << YAML::Value << exact_text(set.air_min_c);
      out << YAML::Key << "air_max_c" << YAML::Value << exact_text(set.air_max_c);
    }
    out << YAML::Key << "axes" << YAML::Value << YAML::BeginSeq;
    for (const AxisCoefficients& axis : set.axes) {
      const alignment::Cubic& c = axis.cubic;
      out << YAML::BeginMap;
      out << YAML::Key << "axis" << YAML::Value << axis_names[axis.axis];
      out << YAML::Key << "k" << YAML::Value << YAML::Flow << YAML::BeginSeq;
      for (const double k : c.k)
        out << exact_text(k);
      out << YAML::EndSeq;
      out << YAML::Key << "x_min_c" << YAML::Value << exact_text(c.x_min);
      out << YAML::Key << "x_max_c" << YAML::Value << exact_text(c.x_max);
      out << YAML::Key << "rms_residual_mps2" << YAML::Value << exact_text(c.rms_residual);
      out << YAML::Key << "max_residual_mps2" << YAML::Value << exact_text(c.max_residual);
      out << YAML::Key << "points" << YAML::Value << c.points;
      out << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  if (!out.good()) throw std::runtime_error("YAML emitter: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

std::string json_text(const std::vector<CoefficientSet>& sets) {
  // ordered_json keeps the keys in the order of the YAML form.
  nlohmann::ordered_json root;
  root["format"] = std::string(coefficients_format);
  root["version"] = coefficients_version;
  root["sets"] = nlohmann::ordered_json::array();
  for (const CoefficientSet& set : sets) {
    nlohmann::ordered_json item;
    item["imu_serial"] = set.imu_serial;
    item["kind"] = to_string(set.kind);
    item["source"] = set.source;
    if (!std::isnan(set.air_min_c)) {
      item["air_min_c"] = set.air_min_c;
      item["air_max_c"] = set.air_max_c;
    }
    item["axes"] = nlohmann::ordered_json::array();
    for (const AxisCoefficients& axis : set.axes) {
      const alignment::Cubic& c = axis.cubic;
      nlohmann::ordered_json a;
      a["axis"] = axis_names[axis.axis];
      a["k"] = c.k;
      a["x_min_c"] = c.x_min;
      a["x_max_c"] = c.x_max;
      a["rms_residual_mps2"] = c.rms_residual;
      a["max_residual_mps2"] = c.max_residual;
      a["points"] = c.points;
      item["axes"].push_back(std::move(a));
    }
    root["sets"].push_back(std::move(item));
  }
  // nlohmann writes the shortest text that reads back as the same double.
  // Text stored before it was checked may hold invalid UTF-8: replaced, never thrown.
  return root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

// A JSON value that knows its JSON pointer, with the accessors of devices::config::YamlNode,
// so one reader serves both formats and every error names the file and the key path.
class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, nlohmann::json::json_pointer pointer,
           const std::string& file)
      : value_(&value), pointer_(std::move(pointer)), file_(&file) {}

  [[noreturn]] void fail(const std::string& reason) const {
    throw devices::InputError(*file_, pointer_.to_string(), reason);
  }

  JsonNode operator[](std::string_view key) const {
    if (!value_->is_object()) fail("expected an object with the key '" + std::string(key) + "'");
    const auto it = value_->find(std::string(key));
    if (it == value_->end() || it->is_null()) {
      JsonNode(*value_, pointer_ / std::string(key), *file_).fail("missing key");
    }
    return JsonNode(*it, pointer_ / std::string(key), *file_);
  }

  std::optional<JsonNode> optional(std::string_view key) const {
    if (!value_->is_object()) fail("expected an object with the key '" + std::string(key) + "'");
    const auto it = value_->find(std::string(key));
    if (it == value_->end() || it->is_null()) return std::nullopt;
    return JsonNode(*it, pointer_ / std::string(key), *file_);
  }

  void allow_only(std::initializer_list<std::string_view> keys) const {
    if (!value_->is_object()) fail("expected an object");
    for (const auto& [key, value] : value_->items()) {
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string known;
        for (const std::string_view k : keys)
          known += (known.empty() ? "" : ", ") + std::string(k);
        JsonNode(value, pointer_ / key, *file_).fail("unknown key (known: " + known + ")");
      }
    }
  }

  std::vector<JsonNode> items() const {
    if (!value_->is_array()) fail("expected an array");
    std::vector<JsonNode> out;
    for (std::size_t i = 0; i < value_->size(); ++i) {
      out.emplace_back((*value_)[i], pointer_ / i, *file_);
    }
    return out;
  }

  std::string as_string() const {
    if (!value_->is_string()) fail("expected a string");
    return value_->get<std::string>();
  }

  double as_double() const {
    if (!value_->is_number()) fail(value_->dump() + " is not a number");
    const auto value = value_->get<double>();
    if (!std::isfinite(value)) fail(value_->dump() + " is not a finite number");
    return value;
  }

  std::int64_t as_int(std::int64_t lo, std::int64_t hi) const {
    if (!value_->is_number_integer()) fail(value_->dump() + " is not an integer");
    // An unsigned beyond int64 is out of any range asked for here.
    const bool huge =
        value_->is_number_unsigned() && !std::in_range<std::int64_t>(value_->get<std::uint64_t>());
    const auto value = huge ? hi : value_->get<std::int64_t>();
    if (huge || value < lo || value > hi) {
      fail(value_->dump() + " is out of range " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    return value;
  }

 private:
  const nlohmann::json* value_;
  nlohmann::json::json_pointer pointer_;
  const std::string* file_;
};

template <typename Node>
AxisCoefficients read_axis(const Node& node, std::array<bool, 3>& seen) {
  node.allow_only(
      {"axis", "k", "x_min_c", "x_max_c", "rms_residual_mps2", "max_residual_mps2", "points"});
  AxisCoefficients a;
  const Node name = node["axis"];
  const auto it = std::find(axis_names.begin(), axis_names.end(), name.as_string());
  if (it == axis_names.end()) name.fail("expected x, y or z");
  a.axis = static_cast<std::size_t>(it - axis_names.begin());
  if (seen[a.axis]) name.fail("axis given twice");
  seen[a.axis] = true;
  const Node k = node["k"];
  const std::vector<Node> ks = k.items();
  if (ks.size() != a.cubic.k.size()) k.fail("expected the four coefficients k0..k3");
  for (std::size_t i = 0; i < ks.size(); ++i)
    a.cubic.k[i] = ks[i].as_double();
  a.cubic.x_min = node["x_min_c"].as_double();
  a.cubic.x_max = node["x_max_c"].as_double();
  a.cubic.rms_residual = node["rms_residual_mps2"].as_double();
  a.cubic.max_residual = node["max_residual_mps2"].as_double();
  a.cubic.points =
      static_cast<std::size_t>(node["points"].as_int(0, std::numeric_limits<std::int64_t>::max()));
  return a;
}

template <typename Node>
CoefficientSet read_set(const Node& node) {
  node.allow_only({"imu_serial", "kind", "source", "air_min_c", "air_max_c", "axes"});
  CoefficientSet set;
  set.imu_serial = node["imu_serial"].as_string();
  const Node kind = node["kind"];
  const std::optional<CoefficientKind> parsed = enum_from(kind.as_string(), coefficient_kinds);
  if (!parsed) kind.fail("expected temperature or slope");
  set.kind = *parsed;
  set.source = node["source"].as_string();
  if (const auto lo = node.optional("air_min_c")) {
    set.air_min_c = lo->as_double();
    set.air_max_c = node["air_max_c"].as_double();
    if (!(set.air_min_c <= set.air_max_c)) lo->fail("is above air_max_c");
  }
  const Node axes = node["axes"];
  std::array<bool, 3> seen{};
  for (const Node& item : axes.items())
    set.axes.push_back(read_axis(item, seen));
  if (set.axes.size() != seen.size()) axes.fail("expected the three axes x, y and z");
  return set;
}

template <typename Node>
std::vector<CoefficientSet> read_sets(const Node& root) {
  root.allow_only({"format", "version", "sets"});
  const Node format = root["format"];
  if (format.as_string() != coefficients_format) {
    format.fail("expected '" + std::string(coefficients_format) + "': not a coefficients file");
  }
  const Node version = root["version"];
  if (version.as_int(1, std::numeric_limits<int>::max()) > coefficients_version) {
    version.fail("this build reads versions 1 to " + std::to_string(coefficients_version));
  }
  std::vector<CoefficientSet> sets;
  for (const Node& item : root["sets"].items())
    sets.push_back(read_set(item));
  return sets;
}

std::vector<CoefficientSet> read_json(const fs::path& file, const std::string& text) {
  const std::string name = file.string();
  // Checked first, so that the parser's message cannot quote bytes that are not text.
  devices::check_text_file(text, name);
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // what() is "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
    const std::string what = e.what();
    const auto prefix = what.find("] ");
    throw devices::InputError(name, "",
                              prefix == std::string::npos ? what : what.substr(prefix + 2));
  }
  const JsonNode node(root, nlohmann::json::json_pointer(), name);
  if (!root.is_object()) node.fail("expected a JSON object at the top level");
  return read_sets(node);
}

}  // namespace

const char* to_string(CampaignState state) noexcept {
  switch (state) {
    case CampaignState::running:
      return "running";
    case CampaignState::complete:
      return "complete";
    case CampaignState::error:
      return "error";
    case CampaignState::aborted:
      return "aborted";
  }
  return "?";
}

Store::Store(const fs::path& file) : file_(file) {
  const int rc =
      sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    const std::string reason = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    throw std::runtime_error(file.string() + ": cannot open: " + reason);
  }
  try {
    // A writer holds the lock for one commit (milliseconds); 5 s rides out a checkpoint or a
    // second process (a report) without failing.
    sqlite3_busy_timeout(db_, 5000);
    // Checked before anything is written (even the journal mode), so a refused file is left
    // as it was.
    const int version = checked_version(db_, file_);
    configure(db_, file_);
    migrate(db_, file_, version);
  } catch (...) {
    sqlite3_close_v2(db_);
    throw;
  }
}

void Store::check() {
  std::string problem;
  std::size_t problems = 0;
  try {
    // quick_check reads every page (O(N), no index cross-checks): seconds for a store of years.
    Statement check(db_, file_, "PRAGMA quick_check");
    while (check.next()) {
      if (problems++ == 0) problem = check.text(0);
    }
  } catch (const StoreError& e) {
    // A page too broken to check fails the check itself.
    if ((e.code() & 0xFF) != SQLITE_CORRUPT) throw;
    problem = sqlite3_errstr(SQLITE_CORRUPT);
    problems = 1;
  }
  if (problem != "ok") {
    // Its rows may span lines ("*** in database main ***\nPage 5: ..."): the message is one.
    std::replace(problem.begin(), problem.end(), '\n', ' ');
    throw StoreError(file_.string() + ": the store is corrupt (PRAGMA quick_check: " + problem +
                         (problems > 1 ? "; and " + std::to_string(problems - 1) + " more" : "") +
                         ")",
                     SQLITE_CORRUPT);
  }
  // SQLite opens a file it may not write read-only without a word: say so before any write.
  if (sqlite3_db_readonly(db_, "main") == 1) {
    throw StoreError(file_.string() + ": the store is read-only (it cannot be written)",
                     SQLITE_READONLY);
  }
  // A real write, rolled back: a schema change dirties the store's first page.
  Transaction transaction(db_, file_, Transaction::Kind::write);
  exec(db_, file_, "CREATE TABLE store_write_check (x INTEGER) STRICT");
}

bool StoreError::unwritable() const noexcept {
  switch (code_ & 0xFF) {
    case SQLITE_FULL:
    case SQLITE_READONLY:
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_IOERR:
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
      return true;
    default:
      return false;
  }
}

Store::~Store() {
  sqlite3_close_v2(db_);
}

int Store::schema_version() noexcept {
  return static_cast<int>(migrations.size());
}

std::int64_t Store::create_campaign(const CampaignRecord& campaign,
                                    const std::vector<StepRecord>& steps) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement insert(db_, file_,
                   "INSERT INTO campaigns (name, file, text, bench_file, imu_serial, state, "
                   "message, created_utc, bench_duration_s, wall_duration_s) "
                   "VALUES (?1, ?2, ?3, ?4, ?5, ?6, '', ?7, ?8, ?8)");
  insert
      .bind(campaign.name, campaign.file, campaign.text, campaign.bench_file, campaign.imu_serial,
            to_string(CampaignState::running), utc_now(), 0.0)
      .run();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  Statement insert_step(db_, file_,
                        "INSERT INTO steps (campaign_id, step_index, name, kind, total_trials) "
                        "VALUES (?1, ?2, ?3, ?4, ?5)");
  for (const StepRecord& step : steps) {
    insert_step.bind(id, step.index, step.name, step.kind, step.total_trials).run();
  }
  transaction.commit();
  return id;
}

std::optional<CampaignRecord> Store::campaign(std::int64_t id) const {
  Statement select(db_, file_, select_campaign + " WHERE id = ?1");
  if (!select.bind(id).next()) return std::nullopt;
  return read_campaign(select);
}

std::vector<CampaignRecord> Store::campaigns() const {
  Statement select(db_, file_, select_campaign + " ORDER BY id");
  return read_campaigns(select);
}

std::optional<CampaignRecord> Store::unfinished(const std::string& file,
                                                const std::string& bench_file) const {
  Statement select(db_, file_,
                   select_campaign +
                       " WHERE state = ?1 AND file = ?2 AND bench_file = ?3 "
                       "ORDER BY id DESC LIMIT 1");
  if (!select.bind(to_string(CampaignState::running), file, bench_file).next()) {
    return std::nullopt;
  }
  return read_campaign(select);
}

void Store::finish_campaign(std::int64_t id, CampaignState state, const std::string& message,
                            double bench_duration_s, double wall_duration_s) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement update(db_, file_,
                   "UPDATE campaigns SET state = ?2, message = ?3, bench_duration_s = ?4, "
                   "wall_duration_s = ?5 WHERE id = ?1");
  update.bind(id, to_string(state), message, bench_duration_s, wall_duration_s).run();
  if (sqlite3_changes(db_) == 0) {
    throw std::runtime_error(file_.string() + ": no campaign " + std::to_string(id));
  }
  transaction.commit();
}

std::vector<StepRecord> Store::steps(std::int64_t campaign_id) const {
  Statement select(db_, file_,
                   "SELECT step_index, name, kind, total_trials, done_trials, done FROM steps "
                   "WHERE campaign_id = ?1 ORDER BY step_index");
  select.bind(campaign_id);
  std::vector<StepRecord> out;
  while (select.next()) {
    Row row(select);
    StepRecord s;
    s.index = row.integer<std::size_t>();
    s.name = row.text();
    s.kind = row.text();
    s.total_trials = row.integer<std::size_t>();
    s.done_trials = row.integer<std::size_t>();
    s.done = row.integer<int>() != 0;
    out.push_back(std::move(s));
  }
  return out;
}

void Store::finish_step(std::int64_t campaign_id, std::size_t step_index) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement update(db_, file_,
                   "UPDATE steps SET done = 1 WHERE campaign_id = ?1 AND step_index = ?2");
  update.bind(campaign_id, step_index).run();
  if (sqlite3_changes(db_) == 0) {
    throw std::runtime_error(file_.string() + ": campaign " + std::to_string(campaign_id) +
                             " has no step " + std::to_string(step_index));
  }
  transaction.commit();
}

namespace {

// Counts one committed trial or calibration record in its step (inside the caller's
// transaction, so the count and the record commit together).
void count_in_step(sqlite3* db, const fs::path& file, std::int64_t campaign_id,
                   std::size_t step_index) {
  Statement update(db, file,
                   "UPDATE steps SET done_trials = done_trials + 1 "
                   "WHERE campaign_id = ?1 AND step_index = ?2");
  update.bind(campaign_id, step_index).run();
  if (sqlite3_changes(db) == 0) {
    throw std::runtime_error(file.string() + ": campaign " + std::to_string(campaign_id) +
                             " has no step " + std::to_string(step_index));
  }
}

}  // namespace

void Store::add_trial(const TrialRecord& trial) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement existing(db_, file_,
                     "SELECT 1 FROM trials "
                     "WHERE campaign_id = ?1 AND step_index = ?2 AND trial_index = ?3");
  if (existing.bind(trial.campaign_id, trial.step_index, trial.trial_index).next()) {
    throw std::runtime_error(file_.string() + ": campaign " + std::to_string(trial.campaign_id) +
                             ", step " + std::to_string(trial.step_index) + ", trial " +
                             std::to_string(trial.trial_index) +
                             " is already stored (a trial is never stored twice)");
  }
  count_in_step(db_, file_, trial.campaign_id, trial.step_index);
  Statement insert(db_, file_,
                   "INSERT INTO trials (campaign_id, step_index, trial_index, step_name, start, "
                   "outcome, message, outer_deg, middle_deg, inner_deg, truth_heading_deg, "
                   "truth_pitch_deg, truth_roll_deg, power_on_temp_c, start_temp_c, end_temp_c, "
                   "chamber_temp_c, samples, lost_samples, crc_errors, malformed_frames, "
                   "recording, bench_start_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, "
                   "?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23)");
  insert
      .bind(trial.campaign_id, trial.step_index, trial.trial_index, trial.step_name,
            to_string(trial.start), to_string(trial.outcome), trial.message, trial.position_deg[0],
            trial.position_deg[1], trial.position_deg[2], trial.truth_heading_deg,
            trial.truth_pitch_deg, trial.truth_roll_deg, trial.power_on_temp_c, trial.start_temp_c,
            trial.end_temp_c, trial.chamber_temp_c, trial.samples, trial.lost_samples,
            trial.crc_errors, trial.malformed_frames, trial.recording, trial.bench_start_s)
      .run();
  const std::int64_t trial_id = sqlite3_last_insert_rowid(db_);
  Statement insert_alignment(
      db_, file_,
      "INSERT INTO alignments (trial_id, alignment_index, compensation, outcome, message, "
      "heading_deg, pitch_deg, roll_deg, heading_sigma_deg, pitch_sigma_deg, roll_sigma_deg, "
      "heading_error_deg, pitch_error_deg, roll_error_deg, slope_indicator_deg, "
      "slope_indicator_sigma_deg, note) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17)");
  for (std::size_t i = 0; i < trial.alignments.size(); ++i) {
    const AlignmentRecord& a = trial.alignments[i];
    insert_alignment
        .bind(trial_id, i, to_string(a.compensation), to_string(a.outcome), a.message,
              a.heading_deg, a.pitch_deg, a.roll_deg, a.heading_sigma_deg, a.pitch_sigma_deg,
              a.roll_sigma_deg, a.heading_error_deg, a.pitch_error_deg, a.roll_error_deg,
              a.slope_indicator_deg, a.slope_indicator_sigma_deg, a.note)
        .run();
  }
  transaction.commit();
}

std::vector<TrialRecord> Store::trials(std::int64_t campaign_id,
                                       std::optional<std::size_t> step_index) const {
  const Transaction snapshot(db_, file_, Transaction::Kind::read);
  Statement select(db_, file_,
                   "SELECT id, campaign_id, step_index, trial_index, step_name, start, outcome, "
                   "message, outer_deg, middle_deg, inner_deg, truth_heading_deg, "
                   "truth_pitch_deg, truth_roll_deg, power_on_temp_c, start_temp_c, end_temp_c, "
                   "chamber_temp_c, samples, lost_samples, crc_errors, malformed_frames, "
                   "recording, bench_start_s FROM trials "
                   "WHERE campaign_id = ?1 AND (?2 IS NULL OR step_index = ?2) "
                   "ORDER BY step_index, trial_index");
  Statement select_alignments(
      db_, file_,
      "SELECT compensation, outcome, message, heading_deg, pitch_deg, roll_deg, "
      "heading_sigma_deg, pitch_sigma_deg, roll_sigma_deg, heading_error_deg, pitch_error_deg, "
      "roll_error_deg, slope_indicator_deg, slope_indicator_sigma_deg, note FROM alignments "
      "WHERE trial_id = ?1 "
      "ORDER BY alignment_index");
  select.bind(campaign_id, step_index);
  std::vector<TrialRecord> out;
  while (select.next()) {
    Row row(select);
    TrialRecord t;
    const auto id = row.integer<std::int64_t>();
    t.campaign_id = row.integer<std::int64_t>();
    t.step_index = row.integer<std::size_t>();
    t.trial_index = row.integer<std::size_t>();
    t.step_name = row.text();
    t.start = stored_enum(row, starts, file_);
    t.outcome = stored_enum(row, outcomes, file_);
    t.message = row.text();
    for (double& angle : t.position_deg)
      angle = row.real();
    t.truth_heading_deg = row.real();
    t.truth_pitch_deg = row.real();
    t.truth_roll_deg = row.real();
    t.power_on_temp_c = row.real();
    t.start_temp_c = row.real();
    t.end_temp_c = row.real();
    t.chamber_temp_c = row.real();
    t.samples = row.integer<std::uint64_t>();
    t.lost_samples = row.integer<std::uint64_t>();
    t.crc_errors = row.integer<std::uint64_t>();
    t.malformed_frames = row.integer<std::uint64_t>();
    t.recording = row.text();
    t.bench_start_s = row.real();
    select_alignments.bind(id);
    while (select_alignments.next()) {
      Row a_row(select_alignments);
      AlignmentRecord a;
      a.compensation = stored_enum(a_row, compensation_sets, file_);
      a.outcome = stored_enum(a_row, outcomes, file_);
      a.message = a_row.text();
      a.heading_deg = a_row.real();
      a.pitch_deg = a_row.real();
      a.roll_deg = a_row.real();
      a.heading_sigma_deg = a_row.real();
      a.pitch_sigma_deg = a_row.real();
      a.roll_sigma_deg = a_row.real();
      a.heading_error_deg = a_row.real();
      a.pitch_error_deg = a_row.real();
      a.roll_error_deg = a_row.real();
      a.slope_indicator_deg = a_row.real();
      a.slope_indicator_sigma_deg = a_row.real();
      a.note = a_row.text();
      t.alignments.push_back(std::move(a));
    }
    out.push_back(std::move(t));
  }
  return out;
}

void Store::add_calibration_points(std::int64_t campaign_id, std::size_t step_index,
                                   std::size_t record,
                                   const std::vector<CalibrationPoint>& points) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement existing(db_, file_,
                     "SELECT 1 FROM calibration_records "
                     "WHERE campaign_id = ?1 AND step_index = ?2 AND record = ?3");
  if (existing.bind(campaign_id, step_index, record).next()) {
    throw std::runtime_error(file_.string() + ": campaign " + std::to_string(campaign_id) +
                             ", step " + std::to_string(step_index) + ", calibration record " +
                             std::to_string(record) + " is already stored");
  }
  count_in_step(db_, file_, campaign_id, step_index);
  Statement insert_record(db_, file_,
                          "INSERT INTO calibration_records (campaign_id, step_index, record) "
                          "VALUES (?1, ?2, ?3)");
  insert_record.bind(campaign_id, step_index, record).run();
  Statement insert_point(db_, file_,
                         "INSERT INTO calibration_points (campaign_id, step_index, record, "
                         "point_index, argument_c, bias_x_mps2, bias_y_mps2, bias_z_mps2, "
                         "samples) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)");
  for (std::size_t i = 0; i < points.size(); ++i) {
    // The record index is the call's; the point's own `record` field is not trusted over it.
    const CalibrationPoint& p = points[i];
    insert_point
        .bind(campaign_id, step_index, record, i, p.argument_c, p.bias[0], p.bias[1], p.bias[2],
              p.samples)
        .run();
  }
  transaction.commit();
}

std::vector<CalibrationPoint> Store::calibration_points(std::int64_t campaign_id,
                                                        std::size_t step_index) const {
  Statement select(db_, file_,
                   "SELECT record, argument_c, bias_x_mps2, bias_y_mps2, bias_z_mps2, samples "
                   "FROM calibration_points WHERE campaign_id = ?1 AND step_index = ?2 "
                   "ORDER BY record, point_index");
  select.bind(campaign_id, step_index);
  std::vector<CalibrationPoint> out;
  while (select.next()) {
    Row row(select);
    CalibrationPoint p;
    p.record = row.integer<std::size_t>();
    p.argument_c = row.real();
    for (double& bias : p.bias)
      bias = row.real();
    p.samples = row.integer<std::uint64_t>();
    out.push_back(p);
  }
  return out;
}

void Store::add_coefficients(const CoefficientSet& set) {
  check_coefficients(set);
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement insert_set(db_, file_,
                       "INSERT INTO coefficient_sets (imu_serial, kind, campaign_id, source, "
                       "created_utc, air_min_c, air_max_c) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  const std::optional<std::int64_t> campaign_id =
      set.campaign_id == 0 ? std::nullopt : std::optional(set.campaign_id);
  // A NaN (unknown) bound as a double is stored as NULL.
  insert_set
      .bind(set.imu_serial, to_string(set.kind), campaign_id, set.source, utc_now(), set.air_min_c,
            set.air_max_c)
      .run();
  const std::int64_t set_id = sqlite3_last_insert_rowid(db_);
  Statement insert_axis(db_, file_,
                        "INSERT INTO coefficients (set_id, axis, k0, k1, k2, k3, x_min_c, "
                        "x_max_c, rms_residual_mps2, max_residual_mps2, points) "
                        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  for (const AxisCoefficients& axis : set.axes) {
    const alignment::Cubic& c = axis.cubic;
    insert_axis
        .bind(set_id, axis.axis, c.k[0], c.k[1], c.k[2], c.k[3], c.x_min, c.x_max, c.rms_residual,
              c.max_residual, c.points)
        .run();
  }
  transaction.commit();
}

std::optional<CoefficientSet> Store::latest_coefficients(const std::string& imu_serial,
                                                         CoefficientKind kind) const {
  const Transaction snapshot(db_, file_, Transaction::Kind::read);
  Statement select(
      db_, file_,
      select_coefficient_set + " WHERE imu_serial = ?1 AND kind = ?2 ORDER BY id DESC LIMIT 1");
  if (!select.bind(imu_serial, to_string(kind)).next()) return std::nullopt;
  return read_coefficient_set(db_, select);
}

std::vector<CoefficientSet> Store::campaign_coefficients(std::int64_t campaign_id) const {
  const Transaction snapshot(db_, file_, Transaction::Kind::read);
  Statement select(db_, file_, select_coefficient_set + " WHERE campaign_id = ?1 ORDER BY id");
  select.bind(campaign_id);
  std::vector<CoefficientSet> out;
  while (select.next())
    out.push_back(read_coefficient_set(db_, select));
  return out;
}

void Store::add_event(std::int64_t campaign_id, double bench_time_s, const std::string& kind,
                      const std::string& message) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement insert(db_, file_,
                   "INSERT INTO events (campaign_id, wall_utc, bench_time_s, kind, message) "
                   "VALUES (?1, ?2, ?3, ?4, ?5)");
  insert.bind(campaign_id, utc_now(), bench_time_s, kind, message).run();
  transaction.commit();
}

std::vector<EventRecord> Store::events(std::int64_t campaign_id) const {
  Statement select(db_, file_,
                   "SELECT id, wall_utc, bench_time_s, kind, message FROM events "
                   "WHERE campaign_id = ?1 ORDER BY id");
  select.bind(campaign_id);
  std::vector<EventRecord> out;
  while (select.next()) {
    Row row(select);
    EventRecord e;
    e.id = row.integer<std::int64_t>();
    e.wall_utc = row.text();
    e.bench_time_s = row.real();
    e.kind = row.text();
    e.message = row.text();
    out.push_back(std::move(e));
  }
  return out;
}

void Store::add_monitor(std::int64_t campaign_id, std::span<const MonitorRecord> records) {
  if (records.empty()) return;
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement insert(
      db_, file_,
      "INSERT INTO monitor (campaign_id, step_index, bench_time_s, chamber_air_c, "
      "imu_temp_c, "
      "accel_error_x_mps2, accel_error_y_mps2, accel_error_z_mps2, samples, outer_deg, middle_deg, "
      "inner_deg) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  for (const MonitorRecord& r : records) {
    insert
        .bind(campaign_id, r.step_index, r.bench_time_s, r.chamber_air_c, r.imu_temp_c,
              r.accel_error_mps2[0], r.accel_error_mps2[1], r.accel_error_mps2[2], r.samples,
              r.position_deg[0], r.position_deg[1], r.position_deg[2])
        .run();
  }
  transaction.commit();
}

std::vector<MonitorRecord> Store::monitor(std::int64_t campaign_id) const {
  Statement select(db_, file_,
                   "SELECT step_index, bench_time_s, chamber_air_c, imu_temp_c, "
                   "accel_error_x_mps2, accel_error_y_mps2, accel_error_z_mps2, samples, "
                   "outer_deg, middle_deg, inner_deg FROM monitor "
                   "WHERE campaign_id = ?1 ORDER BY rowid");
  select.bind(campaign_id);
  std::vector<MonitorRecord> out;
  while (select.next()) {
    Row row(select);
    MonitorRecord r;
    r.step_index = row.integer<std::size_t>();
    r.bench_time_s = row.real();
    r.chamber_air_c = row.real();
    r.imu_temp_c = row.real();
    for (double& a : r.accel_error_mps2)
      a = row.real();
    r.samples = row.integer<std::uint64_t>();
    for (double& p : r.position_deg)
      p = row.real();
    out.push_back(r);
  }
  return out;
}

alignment::AccelCompensation latest_compensation(const Store& store,
                                                 const std::string& imu_serial) {
  return to_compensation(store.latest_coefficients(imu_serial, CoefficientKind::temperature),
                         store.latest_coefficients(imu_serial, CoefficientKind::slope));
}

void export_coefficients(const std::vector<CoefficientSet>& sets, const fs::path& file) {
  const std::optional<FileType> type = file_type(file);
  if (!type) {
    throw std::runtime_error(file.string() + ": unknown extension (expected .yaml, .yml or .json)");
  }
  for (const CoefficientSet& set : sets)
    check_coefficients(set);
  std::string text;
  try {
    text = *type == FileType::yaml ? yaml_text(sets) : json_text(sets);
  } catch (const nlohmann::json::exception& e) {
    // Text that is not UTF-8 (a serial, a source) cannot be written as JSON.
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  devices::write_file_atomically(file, text, "export_coefficients");
}

std::vector<CoefficientSet> import_coefficients(const fs::path& file) {
  return import_coefficients(file, devices::read_text_file(file));
}

std::vector<CoefficientSet> import_coefficients(const fs::path& file, const std::string& text) {
  const std::optional<FileType> type = file_type(file);
  if (!type) {
    throw devices::InputError(file.string(), "",
                              "unknown extension (expected .yaml, .yml or .json)");
  }
  std::vector<CoefficientSet> sets =
      *type == FileType::yaml ? read_sets(devices::config::parse_yaml(file.string(), text))
                              : read_json(file, text);
  for (CoefficientSet& set : sets) {
    // The fit's own provenance stays beside the file it came in.
    set.source = set.source.empty() ? file.string() : file.string() + " (" + set.source + ")";
    set.campaign_id = 0;
  }
  return sets;
}

// ---------------------------------------------------------------------------------------------
// The daemon's queue

const char* to_string(QueueState state) noexcept {
  switch (state) {
    case QueueState::queued:
      return "queued";
    case QueueState::running:
      return "running";
    case QueueState::finished:
      return "finished";
  }
  return "?";
}

std::int64_t Store::enqueue(const std::string& file, const std::string& text,
                            const std::string& name) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement insert(db_, file_,
                   "INSERT INTO queue (file, text, name, submitted_utc, state, message) "
                   "VALUES (?1, ?2, ?3, ?4, ?5, '')");
  insert.bind(file, text, name, utc_now(), to_string(QueueState::queued)).run();
  const std::int64_t id = sqlite3_last_insert_rowid(db_);
  transaction.commit();
  return id;
}

std::vector<QueueEntry> Store::queue() const {
  Statement select(db_, file_,
                   "SELECT id, file, text, name, submitted_utc, state, campaign_id, message "
                   "FROM queue ORDER BY id");
  std::vector<QueueEntry> out;
  while (select.next()) {
    Row row(select);
    QueueEntry e;
    e.id = row.integer<std::int64_t>();
    e.file = row.text();
    e.text = row.text();
    e.name = row.text();
    e.submitted_utc = row.text();
    const std::string state = row.text();
    e.state = state == "queued"    ? QueueState::queued
              : state == "running" ? QueueState::running
                                   : QueueState::finished;
    if (row.is_null()) {
      row.skip();
    } else {
      e.campaign_id = row.integer<std::int64_t>();
    }
    e.message = row.text();
    out.push_back(std::move(e));
  }
  return out;
}

void Store::set_queue_state(std::int64_t id, QueueState state, std::int64_t campaign_id,
                            const std::string& message) {
  Transaction transaction(db_, file_, Transaction::Kind::write);
  Statement update(db_, file_,
                   "UPDATE queue SET state = ?2, campaign_id = ?3, message = ?4 WHERE id = ?1");
  update
      .bind(id, to_string(state),
            campaign_id == 0 ? std::nullopt : std::optional<std::int64_t>(campaign_id), message)
      .run();
  if (sqlite3_changes(db_) == 0) {
    throw std::runtime_error(file_.string() + ": no queue entry " + std::to_string(id));
  }
  transaction.commit();
}

}  // namespace procedures
