#include "procedures/store/schema.hpp"

#include <algorithm>
#include <array>
#include <map>
#include <stdexcept>
#include <string>

#include <sqlite3.h>

#include "procedures/store/record_columns.hpp"

namespace procedures::store {
namespace {

// PRAGMA application_id of a bench store ("BNCH"), set by migration 1: it tells a store from
// any other SQLite file, which must never be migrated into one.
constexpr std::int64_t bench_application_id = 0x424E4348;

// The trials table as migration 1 made it and migration 4 rebuilt it (for its start CHECK),
// named `name`, with the start names `starts` (SQL string literals).
std::string trials_sql(const std::string& name, const std::string& starts) {
  std::string sql = "CREATE TABLE " + name + R"sql( (
  id INTEGER PRIMARY KEY,
  campaign_id INTEGER NOT NULL,
  step_index INTEGER NOT NULL,
  trial_index INTEGER NOT NULL CHECK (trial_index >= 0),
  step_name TEXT NOT NULL,
  start TEXT NOT NULL CHECK (start IN )sql" +
                    std::string("(") + starts + ")" + R"sql(),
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
)sql";
  return sql;
}

// Migration i takes PRAGMA user_version from i to i + 1. A released migration's SQL is never
// edited (the trials table's text, which 1 and 4 share, is made by one function); a later schema
// change is a column with its `since` in a record table, or a script appended here.
//
// Tables are STRICT, so a column holds only its declared type. Doubles are in ANY columns:
// SQLite writes an integral value of a REAL column as an integer, which turns -0.0 into 0,
// whereas ANY keeps the 8 bytes of sqlite3_bind_double as they were bound.
const std::array<std::string, 4> released_migrations{
    R"sql(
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

)sql" + trials_sql("trials", "'cold', 'warm'") +
        R"sql(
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
)sql" + trials_sql("trials_v4", "'cold', 'warm', 'restart'") +
        R"sql(INSERT INTO trials_v4 SELECT * FROM trials;
DROP TABLE trials;
ALTER TABLE trials_v4 RENAME TO trials;
-- The slope-bias indicator's 1-sigma and what the compensation did not apply.
ALTER TABLE alignments ADD COLUMN slope_indicator_sigma_deg ANY;
ALTER TABLE alignments ADD COLUMN note TEXT NOT NULL DEFAULT '';
-- A slope set's domain in chamber air (NULL: not known, for sets stored before).
ALTER TABLE coefficient_sets ADD COLUMN air_min_c ANY;
ALTER TABLE coefficient_sets ADD COLUMN air_max_c ANY;
)sql"};

// Scripts of the versions after the released ones, run after the columns their version adds:
// a table rebuilt for a CHECK (SQLite's documented way, with foreign keys off: migrate()).
// Like a released script, one is never edited once released.
const std::map<int, std::string> later_scripts{
    {7, R"sql(
-- The triad kinds of coefficient sets (docs/characterisation.md).
CREATE TABLE coefficient_sets_v7 (
  id INTEGER PRIMARY KEY,
  imu_serial TEXT NOT NULL,
  kind TEXT NOT NULL
    CHECK (kind IN ('temperature', 'slope', 'accelerometer-triad', 'gyro-triad')),
  campaign_id INTEGER REFERENCES campaigns (id),
  source TEXT NOT NULL,
  created_utc TEXT NOT NULL,
  air_min_c ANY,
  air_max_c ANY
) STRICT;
INSERT INTO coefficient_sets_v7 SELECT * FROM coefficient_sets;
DROP TABLE coefficient_sets;
ALTER TABLE coefficient_sets_v7 RENAME TO coefficient_sets;
CREATE INDEX coefficient_sets_by_imu ON coefficient_sets (imu_serial, kind, id);
CREATE INDEX coefficient_sets_by_campaign ON coefficient_sets (campaign_id, id);
)sql"},
    {8, R"sql(
-- The daemon's queue (bench/daemon/queue.hpp): the `reporting` state (a campaign ended, its
-- report not yet written) and the count of starts that did not reach the campaign; a finished
-- entry keeps no texts (its campaign's record has them).
CREATE TABLE queue_v8 (
  id INTEGER PRIMARY KEY,
  file TEXT NOT NULL,
  text TEXT NOT NULL,
  name TEXT NOT NULL,
  submitted_utc TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'reporting', 'finished')),
  campaign_id INTEGER REFERENCES campaigns (id),
  message TEXT NOT NULL,
  starts INTEGER NOT NULL DEFAULT 0 CHECK (starts >= 0)
) STRICT;
INSERT INTO queue_v8 (id, file, text, name, submitted_utc, state, campaign_id, message)
  SELECT id, file, CASE WHEN state = 'finished' THEN '' ELSE text END, name, submitted_utc, state,
         campaign_id, message FROM queue;
DROP TABLE queue;
ALTER TABLE queue_v8 RENAME TO queue;
)sql"},
};

// The columns that migration `version` adds, from each table's `since`: "ALTER TABLE t ADD
// COLUMN name declaration;" for every column of a version after the released scripts.
template <typename Record>
void add_columns(std::string& sql, const Table<Record>& table, int version) {
  for (const Column<Record>& c : table.columns) {
    if (c.since == version) {
      sql += std::string("ALTER TABLE ") + table.name + " ADD COLUMN " + c.name + " " +
             c.declaration + ";\n";
    }
  }
}

// Applies `f` to every table of the store.
template <typename F>
void for_each_table(F&& f) {
  f(campaigns_table);
  f(steps_table);
  f(trials_table);
  f(alignments_table);
  f(calibration_records_table);
  f(calibration_points_table);
  f(coefficient_sets_table);
  f(coefficients_table);
  f(events_table);
  f(monitor_table);
}

int latest_version() {
  int version = static_cast<int>(released_migrations.size());
  for_each_table([&](const auto& table) {
    for (const auto& c : table.columns)
      version = std::max(version, c.since);
  });
  if (!later_scripts.empty()) version = std::max(version, later_scripts.rbegin()->first);
  return version;
}

// The script that takes PRAGMA user_version from `version` - 1 to `version`.
std::string migration(int version) {
  if (version <= static_cast<int>(released_migrations.size())) {
    return released_migrations[static_cast<std::size_t>(version - 1)];
  }
  std::string sql;
  for_each_table([&](const auto& table) { add_columns(sql, table, version); });
  if (const auto script = later_scripts.find(version); script != later_scripts.end())
    sql += script->second;
  return sql;
}

}  // namespace

int schema_version() noexcept {
  return latest_version();
}

void configure(const Database& db) {
  {
    // WAL: readers never block the writer, and a commit is one append to the log.
    Statement journal(db, "PRAGMA journal_mode = WAL");
    const std::string mode = journal.next() ? journal.text(0) : "";
    if (mode != "wal") {
      throw std::runtime_error(db.file().string() + ": cannot use WAL mode (journal mode '" + mode +
                               "')");
    }
  }
  // FULL syncs the log at every commit: with NORMAL a power cut may lose the last commits.
  db.exec("PRAGMA synchronous = FULL");
  db.exec("PRAGMA foreign_keys = ON");
}

// The store's schema version, after refusing a file that is not a store or is newer.
int checked_version(const Database& db) {
  Statement query(db,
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
    throw std::runtime_error(db.file().string() +
                             ": an SQLite database, but not a bench store (application_id " +
                             std::to_string(application_id) + ")");
  }
  // A negative version is no schema this or any build wrote (no migration leads from it): the
  // file is refused like a newer one, never migrated.
  if (version < 0) {
    throw std::runtime_error(db.file().string() + ": store schema version " +
                             std::to_string(version) +
                             " is not a version any build writes (this build's is " +
                             std::to_string(schema_version()) + ")");
  }
  if (version > schema_version()) {
    throw std::runtime_error(db.file().string() + ": store schema version " +
                             std::to_string(version) + " is newer than this build's version " +
                             std::to_string(schema_version()));
  }
  return version;
}

// Runs the migrations after `version`, each in its own transaction. A migration may rebuild a
// table (SQLite's procedure, lang_altertable "other kinds of table schema changes"): foreign
// keys are off while it runs, and it commits only if none is broken.
void migrate(const Database& db, int version) {
  if (version == schema_version()) return;
  db.exec("PRAGMA foreign_keys = OFF");
  // Back on however the migrations end (a failed one leaves the store as it was).
  struct ForeignKeysOn {
    const Database& db;
    ~ForeignKeysOn() {
      sqlite3_exec(db.handle(), "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr);
    }
  } on{db};
  while (version < schema_version()) {
    Transaction transaction(db, Transaction::Kind::write);
    // Another process may have migrated since the check: look again under the write lock.
    version = checked_version(db);
    if (version == schema_version()) break;
    db.exec(migration(version + 1));
    Statement broken(db, "PRAGMA foreign_key_check");
    if (broken.next()) {
      throw std::runtime_error(db.file().string() + ": migration to version " +
                               std::to_string(version + 1) + " would break a reference of table " +
                               broken.text(0));
    }
    // PRAGMA takes no bound parameters; the number is this build's own constant.
    db.exec("PRAGMA user_version = " + std::to_string(version + 1));
    transaction.commit();
    ++version;
  }
}

}  // namespace procedures::store
