#include "procedures/store.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <sqlite3.h>

#include "procedures/store/record_columns.hpp"
#include "procedures/store/schema.hpp"

namespace procedures {
namespace {

using store::Row;
using store::Statement;
using store::Transaction;

// Counts one committed trial or calibration record in its step (inside the caller's
// transaction, so the count and the record commit together).
void count_in_step(const store::Database& db, std::int64_t campaign_id, std::size_t step_index) {
  Statement update(db,
                   "UPDATE steps SET done_trials = done_trials + 1 "
                   "WHERE campaign_id = ?1 AND step_index = ?2");
  update.bind(campaign_id, step_index).run();
  if (db.changes() == 0) {
    throw std::runtime_error(db.file().string() + ": campaign " + std::to_string(campaign_id) +
                             " has no step " + std::to_string(step_index));
  }
}

// Throws for an UPDATE that changed no row: `what` names the row that is not there.
void expect_changed(const store::Database& db, const std::string& what) {
  if (db.changes() == 0) throw std::runtime_error(db.file().string() + ": no " + what);
}

const std::string select_campaign = store::select_sql(store::campaigns_table, {"id"});

CampaignRecord read_campaign(const Statement& statement) {
  Row row(statement);
  CampaignRecord c;
  row.read(c.id);
  store::read_columns(row, store::campaigns_table, c);
  return c;
}

std::vector<CampaignRecord> read_campaigns(Statement& statement) {
  std::vector<CampaignRecord> out;
  while (statement.next())
    out.push_back(read_campaign(statement));
  return out;
}

const std::string select_coefficient_set = store::select_sql(store::coefficient_sets_table, {"id"});

// Reads the set of the current row and its axes (call inside a read transaction).
CoefficientSet read_coefficient_set(const store::Database& db, const Statement& statement) {
  Row row(statement);
  CoefficientSet set;
  row.read(set.id);
  store::read_columns(row, store::coefficient_sets_table, set);
  Statement select(
      db, store::select_sql(store::coefficients_table) + " WHERE set_id = ?1 ORDER BY axis");
  select.bind(set.id);
  while (select.next()) {
    Row axis_row(select);
    AxisCoefficients& a = set.axes.emplace_back();
    store::read_columns(axis_row, store::coefficients_table, a);
  }
  return set;
}

}  // namespace

Store::Store(const std::filesystem::path& file, StoreAccess access)
    : db_(file, access == StoreAccess::read) {
  // Checked before anything is written (even the journal mode), so a refused file is left as
  // it was.
  opened_version_ = store::checked_version(db_);
  if (access == StoreAccess::read) {
    if (opened_version_ == 0) {
      throw std::runtime_error(file.string() + ": an empty SQLite file, not a bench store");
    }
    if (opened_version_ < store::schema_version()) {
      throw StoreMigrationNeeded(
          file.string() + ": store schema version " + std::to_string(opened_version_) +
              " is older than this build's version " + std::to_string(store::schema_version()) +
              ", and a read-only open does not migrate it",
          opened_version_);
    }
    // No statement of this connection writes, even by mistake (docs/store.md, "Opening").
    db_.exec("PRAGMA query_only = ON");
    return;
  }
  store::configure(db_);
  store::migrate(db_, opened_version_);
}

void Store::check() {
  std::string problem;
  std::size_t problems = 0;
  try {
    // quick_check reads every page (O(N), no index cross-checks): seconds for a store of years.
    Statement check(db_, "PRAGMA quick_check");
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
    throw StoreError(
        db_.file().string() + ": the store is corrupt (PRAGMA quick_check: " + problem +
            (problems > 1 ? "; and " + std::to_string(problems - 1) + " more" : "") + ")",
        SQLITE_CORRUPT);
  }
  // SQLite opens a file it may not write read-only without a word: say so before any write.
  if (sqlite3_db_readonly(db_.handle(), "main") == 1) {
    throw StoreError(db_.file().string() + ": the store is read-only (it cannot be written)",
                     SQLITE_READONLY);
  }
  // A real write, rolled back: a schema change dirties the store's first page.
  Transaction transaction(db_, Transaction::Kind::write);
  db_.exec("CREATE TABLE store_write_check (x INTEGER) STRICT");
}

Store::~Store() = default;

int Store::schema_version() noexcept {
  return store::schema_version();
}

std::int64_t Store::create_campaign(const CampaignRecord& campaign,
                                    const std::vector<StepRecord>& steps) {
  Transaction transaction(db_, Transaction::Kind::write);
  CampaignRecord row = campaign;
  row.state = CampaignState::running;
  row.message.clear();
  row.created_utc = store::utc_now();
  row.bench_duration_s = 0.0;
  row.wall_duration_s = 0.0;
  Statement insert(db_, store::insert_sql(store::campaigns_table));
  insert.reset();
  store::bind_columns(insert, 1, store::campaigns_table, row);
  insert.run();
  const std::int64_t id = db_.last_insert_rowid();
  Statement insert_step(db_, store::insert_sql(store::steps_table, {"campaign_id"}));
  for (StepRecord step : steps) {
    step.done_trials = 0;
    step.done = false;
    insert_step.bind(id);
    store::bind_columns(insert_step, 2, store::steps_table, step);
    insert_step.run();
  }
  transaction.commit();
  return id;
}

std::optional<CampaignRecord> Store::campaign(std::int64_t id) const {
  Statement select(db_, select_campaign + " WHERE id = ?1");
  if (!select.bind(id).next()) return std::nullopt;
  return read_campaign(select);
}

std::vector<CampaignRecord> Store::campaigns() const {
  Statement select(db_, select_campaign + " ORDER BY id");
  return read_campaigns(select);
}

std::optional<CampaignRecord> Store::unfinished(const std::string& file,
                                                const std::string& bench_file) const {
  Statement select(db_, select_campaign +
                            " WHERE state = ?1 AND file = ?2 AND bench_file = ?3 "
                            "ORDER BY id DESC LIMIT 1");
  if (!select.bind(CampaignState::running, file, bench_file).next()) return std::nullopt;
  return read_campaign(select);
}

void Store::finish_campaign(std::int64_t id, CampaignState state, const std::string& message,
                            double bench_duration_s, double wall_duration_s) {
  Transaction transaction(db_, Transaction::Kind::write);
  Statement update(db_,
                   "UPDATE campaigns SET state = ?2, message = ?3, bench_duration_s = ?4, "
                   "wall_duration_s = ?5 WHERE id = ?1");
  update.bind(id, state, message, bench_duration_s, wall_duration_s).run();
  expect_changed(db_, "campaign " + std::to_string(id));
  transaction.commit();
}

std::vector<StepRecord> Store::steps(std::int64_t campaign_id) const {
  Statement select(
      db_, store::select_sql(store::steps_table) + " WHERE campaign_id = ?1 ORDER BY step_index");
  select.bind(campaign_id);
  std::vector<StepRecord> out;
  while (select.next()) {
    Row row(select);
    store::read_columns(row, store::steps_table, out.emplace_back());
  }
  return out;
}

void Store::finish_step(std::int64_t campaign_id, std::size_t step_index,
                        const std::vector<Outcome>& verdicts) {
  Transaction transaction(db_, Transaction::Kind::write);
  Statement update(db_,
                   "UPDATE steps SET done = 1, verdicts = ?3 "
                   "WHERE campaign_id = ?1 AND step_index = ?2");
  update.bind(campaign_id, step_index, verdicts).run();
  if (db_.changes() == 0) {
    throw std::runtime_error(db_.file().string() + ": campaign " + std::to_string(campaign_id) +
                             " has no step " + std::to_string(step_index));
  }
  transaction.commit();
}

void Store::add_trial(const TrialRecord& trial) {
  Transaction transaction(db_, Transaction::Kind::write);
  Statement existing(db_,
                     "SELECT 1 FROM trials "
                     "WHERE campaign_id = ?1 AND step_index = ?2 AND trial_index = ?3");
  if (existing.bind(trial.campaign_id, trial.step_index, trial.trial_index).next()) {
    throw std::runtime_error(
        db_.file().string() + ": campaign " + std::to_string(trial.campaign_id) + ", step " +
        std::to_string(trial.step_index) + ", trial " + std::to_string(trial.trial_index) +
        " is already stored (a trial is never stored twice)");
  }
  count_in_step(db_, trial.campaign_id, trial.step_index);
  Statement insert(db_, store::insert_sql(store::trials_table));
  insert.reset();
  store::bind_columns(insert, 1, store::trials_table, trial);
  insert.run();
  const std::int64_t trial_id = db_.last_insert_rowid();
  Statement insert_alignment(
      db_, store::insert_sql(store::alignments_table, {"trial_id", "alignment_index"}));
  for (std::size_t i = 0; i < trial.alignments.size(); ++i) {
    insert_alignment.bind(trial_id, i);
    store::bind_columns(insert_alignment, 3, store::alignments_table, trial.alignments[i]);
    insert_alignment.run();
  }
  transaction.commit();
}

std::vector<TrialRecord> Store::trials(std::int64_t campaign_id,
                                       std::optional<std::size_t> step_index) const {
  const Transaction snapshot(db_, Transaction::Kind::read);
  Statement select(db_, store::select_sql(store::trials_table, {"id"}) +
                            " WHERE campaign_id = ?1 AND (?2 IS NULL OR step_index = ?2) "
                            "ORDER BY step_index, trial_index");
  Statement select_alignments(db_, store::select_sql(store::alignments_table) +
                                       " WHERE trial_id = ?1 ORDER BY alignment_index");
  select.bind(campaign_id, step_index);
  std::vector<TrialRecord> out;
  while (select.next()) {
    Row row(select);
    TrialRecord& t = out.emplace_back();
    const auto id = row.integer<std::int64_t>();
    store::read_columns(row, store::trials_table, t);
    select_alignments.bind(id);
    while (select_alignments.next()) {
      Row a_row(select_alignments);
      store::read_columns(a_row, store::alignments_table, t.alignments.emplace_back());
    }
  }
  return out;
}

void Store::add_calibration_points(std::int64_t campaign_id, std::size_t step_index,
                                   std::size_t record, const std::vector<CalibrationPoint>& points,
                                   const CalibrationRecordInfo& info) {
  Transaction transaction(db_, Transaction::Kind::write);
  Statement existing(db_,
                     "SELECT 1 FROM calibration_records "
                     "WHERE campaign_id = ?1 AND step_index = ?2 AND record = ?3");
  if (existing.bind(campaign_id, step_index, record).next()) {
    throw std::runtime_error(db_.file().string() + ": campaign " + std::to_string(campaign_id) +
                             ", step " + std::to_string(step_index) + ", calibration record " +
                             std::to_string(record) + " is already stored");
  }
  count_in_step(db_, campaign_id, step_index);
  Statement insert_record(db_, store::insert_sql(store::calibration_records_table,
                                                 {"campaign_id", "step_index", "record"}));
  insert_record.bind(campaign_id, step_index, record);
  store::bind_columns(insert_record, 4, store::calibration_records_table, info);
  insert_record.run();
  Statement insert_point(db_,
                         store::insert_sql(store::calibration_points_table,
                                           {"campaign_id", "step_index", "record", "point_index"}));
  for (std::size_t i = 0; i < points.size(); ++i) {
    // The record index is the call's; the point's own `record` field is not trusted over it.
    insert_point.bind(campaign_id, step_index, record, i);
    store::bind_columns(insert_point, 5, store::calibration_points_table, points[i]);
    insert_point.run();
  }
  transaction.commit();
}

std::vector<CalibrationPoint> Store::calibration_points(std::int64_t campaign_id,
                                                        std::size_t step_index) const {
  Statement select(db_, store::select_sql(store::calibration_points_table, {"record"}) +
                            " WHERE campaign_id = ?1 AND step_index = ?2 "
                            "ORDER BY record, point_index");
  select.bind(campaign_id, step_index);
  std::vector<CalibrationPoint> out;
  while (select.next()) {
    Row row(select);
    CalibrationPoint& p = out.emplace_back();
    row.read(p.record);
    store::read_columns(row, store::calibration_points_table, p);
  }
  return out;
}

std::map<std::size_t, CalibrationRecordInfo> Store::calibration_records(
    std::int64_t campaign_id, std::size_t step_index) const {
  Statement select(db_, store::select_sql(store::calibration_records_table, {"record"}) +
                            " WHERE campaign_id = ?1 AND step_index = ?2 ORDER BY record");
  select.bind(campaign_id, step_index);
  std::map<std::size_t, CalibrationRecordInfo> out;
  while (select.next()) {
    Row row(select);
    std::size_t record = 0;
    row.read(record);
    store::read_columns(row, store::calibration_records_table, out[record]);
  }
  return out;
}

void Store::add_coefficients(const CoefficientSet& set) {
  check_coefficients(set);
  Transaction transaction(db_, Transaction::Kind::write);
  CoefficientSet row = set;
  row.created_utc = store::utc_now();
  // A NaN domain (unknown) bound as a double is stored as NULL.
  Statement insert_set(db_, store::insert_sql(store::coefficient_sets_table));
  insert_set.reset();
  store::bind_columns(insert_set, 1, store::coefficient_sets_table, row);
  insert_set.run();
  const std::int64_t set_id = db_.last_insert_rowid();
  Statement insert_axis(db_, store::insert_sql(store::coefficients_table, {"set_id"}));
  for (const AxisCoefficients& axis : set.axes) {
    insert_axis.bind(set_id);
    store::bind_columns(insert_axis, 2, store::coefficients_table, axis);
    insert_axis.run();
  }
  transaction.commit();
}

std::optional<CoefficientSet> Store::latest_coefficients(const std::string& imu_serial,
                                                         CoefficientKind kind) const {
  const Transaction snapshot(db_, Transaction::Kind::read);
  Statement select(db_, select_coefficient_set +
                            " WHERE imu_serial = ?1 AND kind = ?2 ORDER BY id DESC LIMIT 1");
  if (!select.bind(imu_serial, kind).next()) return std::nullopt;
  return read_coefficient_set(db_, select);
}

std::optional<CoefficientSet> Store::coefficient_set(std::int64_t id) const {
  const Transaction snapshot(db_, Transaction::Kind::read);
  Statement select(db_, select_coefficient_set + " WHERE id = ?1");
  if (!select.bind(id).next()) return std::nullopt;
  return read_coefficient_set(db_, select);
}

std::vector<CoefficientSet> Store::campaign_coefficients(std::int64_t campaign_id) const {
  const Transaction snapshot(db_, Transaction::Kind::read);
  Statement select(db_, select_coefficient_set + " WHERE campaign_id = ?1 ORDER BY id");
  select.bind(campaign_id);
  std::vector<CoefficientSet> out;
  while (select.next())
    out.push_back(read_coefficient_set(db_, select));
  return out;
}

void Store::add_event(std::int64_t campaign_id, double bench_time_s, const std::string& kind,
                      const std::string& message) {
  Transaction transaction(db_, Transaction::Kind::write);
  const EventRecord event{0, store::utc_now(), bench_time_s, kind, message};
  Statement insert(db_, store::insert_sql(store::events_table, {"campaign_id"}));
  insert.bind(campaign_id);
  store::bind_columns(insert, 2, store::events_table, event);
  insert.run();
  transaction.commit();
}

std::vector<EventRecord> Store::events(std::int64_t campaign_id) const {
  Statement select(
      db_, store::select_sql(store::events_table, {"id"}) + " WHERE campaign_id = ?1 ORDER BY id");
  select.bind(campaign_id);
  std::vector<EventRecord> out;
  while (select.next()) {
    Row row(select);
    EventRecord& e = out.emplace_back();
    row.read(e.id);
    store::read_columns(row, store::events_table, e);
  }
  return out;
}

void Store::add_monitor(std::int64_t campaign_id, std::span<const MonitorRecord> records) {
  if (records.empty()) return;
  Transaction transaction(db_, Transaction::Kind::write);
  Statement insert(db_, store::insert_sql(store::monitor_table, {"campaign_id"}));
  for (const MonitorRecord& r : records) {
    insert.bind(campaign_id);
    store::bind_columns(insert, 2, store::monitor_table, r);
    insert.run();
  }
  transaction.commit();
}

std::vector<MonitorRecord> Store::monitor(std::int64_t campaign_id) const {
  Statement select(
      db_, store::select_sql(store::monitor_table) + " WHERE campaign_id = ?1 ORDER BY rowid");
  select.bind(campaign_id);
  std::vector<MonitorRecord> out;
  while (select.next()) {
    Row row(select);
    store::read_columns(row, store::monitor_table, out.emplace_back());
  }
  return out;
}

alignment::ImuCompensation latest_compensation(const Store& store, const std::string& imu_serial) {
  return to_compensation(
      store.latest_coefficients(imu_serial, CoefficientKind::temperature),
      store.latest_coefficients(imu_serial, CoefficientKind::slope),
      store.latest_coefficients(imu_serial, CoefficientKind::accelerometer_triad),
      store.latest_coefficients(imu_serial, CoefficientKind::gyro_triad));
}

}  // namespace procedures
