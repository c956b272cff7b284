#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "procedures/records.hpp"
#include "procedures/store/sqlite.hpp"

/// The bench store: one SQLite file (WAL mode) holding campaigns, their steps and progress,
/// trials with their results, events and calibration coefficients (docs/store.md). Raw
/// recordings are files beside it, referenced by path. Every write is one transaction, so a
/// crash leaves the store as it was after the last completed write.
namespace procedures {

/// A campaign's row.
struct CampaignRecord {
  std::int64_t id = 0;
  std::string name;
  std::string file;  ///< the campaign file as given
  std::string text;  ///< the texts of every file it read, by path (procedures::stored_text())
  std::string bench_file;
  std::string imu_serial;
  CampaignState state = CampaignState::running;
  std::string message;            ///< why it ended in error or aborted
  std::string created_utc;        ///< ISO 8601
  double bench_duration_s = 0.0;  ///< bench-clock time spent (simulated time on a simulator)
  double wall_duration_s = 0.0;
  /// What its report needs of the bench it ran on, as it was then (schema version 5; NaN, and
  /// `framed` false, in a store written before): the IMU's framing and rate (to decode its
  /// recordings), the heading accuracy its series are judged against, and the site.
  bool framed = false;  ///< whether the framing below was stored
  std::int64_t imu_base_id = 0;
  bool imu_extended = false;
  bool imu_fd = false;
  double imu_rate_hz = std::numeric_limits<double>::quiet_NaN();
  double accuracy_deg = std::numeric_limits<double>::quiet_NaN();
  double latitude_deg = std::numeric_limits<double>::quiet_NaN();
  double height_m = std::numeric_limits<double>::quiet_NaN();
  /// The software that created it, "0.1.0 (commit b0eca74c1d2e)" (schema version 6; empty in
  /// a store written before, and when the runner was given none).
  std::string software_version;
};

/// Progress of one step.
struct StepRecord {
  std::size_t index = 0;
  std::string name;
  std::string kind;  ///< step_kind()
  std::size_t total_trials = 0;
  std::size_t done_trials = 0;  ///< trials (or calibration records) committed
  bool done = false;
  /// What the report takes from the step (schema version 5; empty in a store written before):
  /// a series' or align step's table, start (none for an align step) and compensation list;
  /// a slope calibration's position, temperatures, starts per temperature and record time
  /// (its cross-validation); a static record's start, position and duration (its figures).
  std::string table;
  std::optional<Start> start;
  std::vector<CompensationSet> compensation;
  double position_deg[3] = {0.0, 0.0, 0.0};
  std::vector<double> temperatures_c;
  std::size_t starts_per_temperature = 0;
  double record_s = 0.0;
  /// A series' or align step's verdict per compensation set (in `compensation`'s order),
  /// judged against the campaign's accuracy when the step finished (version 5).
  std::vector<Outcome> verdicts;
};

/// One event of a campaign's history (a step started, a trial repeated, a fault...).
struct EventRecord {
  std::int64_t id = 0;
  std::string wall_utc;  ///< ISO 8601
  double bench_time_s = 0.0;
  std::string kind;  ///< "campaign", "step", "trial", "fault", "calibration", ...
  std::string message;
};

/// A calibration record kept for the fit: the samples of one record reduced to bin means.
/// (Calibrations commit these per record, so an interrupted calibration resumes.)
struct CalibrationPoint {
  std::size_t record = 0;  ///< which record of the step (a dwell, a cold start, a restart)
  /// Bin centre: the temperature [deg C] of an eq. 15 record; the time since power-on [s] of an
  /// eq. 16 record (schema version 9; before it, the rise above the chamber air [deg C]).
  double argument = 0.0;
  double bias[3] = {0.0, 0.0, 0.0};  ///< mean accelerometer error in the bin [m/s^2]
  std::uint64_t samples = 0;
};

/// What a slope calibration's record holds beside its points: how the IMU was switched before
/// the record's power-on and its temperature then (schema version 9).
struct CalibrationRecordInfo {
  alignment::PowerHistory power_history;
  double power_on_temp_c = std::numeric_limits<double>::quiet_NaN();  ///< [deg C]
};

/// How a store is opened (docs/store.md, "Opening").
enum class StoreAccess {
  /// Read-write: created if missing, and migrated to this build's schema version.
  write,
  /// Read-only: never created, migrated or written (PRAGMA query_only: every statement that
  /// would write fails). This build reads its own schema only, so a store of an older version is
  /// refused (StoreMigrationNeeded).
  read,
};

/// A store opened read-only whose schema version is older than this build's: a writer (or a
/// command's `--migrate`) must migrate it before this build can read it.
class StoreMigrationNeeded : public std::runtime_error {
 public:
  StoreMigrationNeeded(const std::string& what, int version)
      : std::runtime_error(what), version_(version) {}
  /// The store's schema version.
  int version() const noexcept { return version_; }

 private:
  int version_;
};

/// The bench store. Not thread-safe: one owner (the runner).
class Store {
 public:
  /// Opens the store: for writing (created if missing, its schema migrated to the current
  /// version), or read-only. Refuses, before SQLite opens it, a path that is not a regular file
  /// (a symbolic link is followed: what counts is the file it names).
  /// \throws std::runtime_error naming the file for a file that is not a store, a store of a
  /// newer or a negative schema version, or any SQLite error; StoreMigrationNeeded for an older
  /// store opened read-only.
  explicit Store(const std::filesystem::path& file, StoreAccess access = StoreAccess::write);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Checks that the store is whole and takes writes, as benchd does before it starts:
  /// PRAGMA quick_check, then a write rolled back.
  /// \throws StoreError naming the file and what is wrong (read-only, corrupt, full).
  void check();

  /// The schema version of this build (PRAGMA user_version after migration).
  static int schema_version() noexcept;
  /// The schema version the file had when it was opened (0 for a store it created): below
  /// schema_version() when this open migrated it.
  int opened_version() const noexcept { return opened_version_; }
  /// The file, as it was given.
  const std::filesystem::path& file() const noexcept { return db_.file(); }

  /// Inserts a campaign (state running) and its steps; returns its id.
  std::int64_t create_campaign(const CampaignRecord& campaign,
                               const std::vector<StepRecord>& steps);
  /// A campaign by id.
  std::optional<CampaignRecord> campaign(std::int64_t id) const;
  /// All campaigns, oldest first.
  std::vector<CampaignRecord> campaigns() const;
  /// The latest campaign in state running of this campaign file (as given) and bench file, if
  /// any: what a run of it resumes, when its stored text is still the files' (docs/store.md).
  std::optional<CampaignRecord> unfinished(const std::string& file,
                                           const std::string& bench_file) const;
  /// Ends a campaign: its state, message and durations.
  void finish_campaign(std::int64_t id, CampaignState state, const std::string& message,
                       double bench_duration_s, double wall_duration_s);

  /// The steps of a campaign, by index.
  std::vector<StepRecord> steps(std::int64_t campaign_id) const;
  /// Marks a step done, with its series' verdicts (StepRecord::verdicts; none for other kinds).
  void finish_step(std::int64_t campaign_id, std::size_t step_index,
                   const std::vector<Outcome>& verdicts = {});

  /// Commits a finished trial and its alignments, and counts it in its step, in one
  /// transaction. \throws std::runtime_error if that trial (campaign, step, trial index)
  /// is already stored: a trial is never stored twice.
  void add_trial(const TrialRecord& trial);
  /// The trials of a campaign in (step, trial) order; of one step when given.
  std::vector<TrialRecord> trials(std::int64_t campaign_id,
                                  std::optional<std::size_t> step_index = std::nullopt) const;

  /// Commits one calibration record's points (and what its record holds beside them) and counts
  /// it in its step, in one transaction.
  void add_calibration_points(std::int64_t campaign_id, std::size_t step_index, std::size_t record,
                              const std::vector<CalibrationPoint>& points,
                              const CalibrationRecordInfo& info = {});
  /// What the records of a calibration step hold beside their points, by record.
  std::map<std::size_t, CalibrationRecordInfo> calibration_records(std::int64_t campaign_id,
                                                                   std::size_t step_index) const;
  /// The points of a calibration step, by record.
  std::vector<CalibrationPoint> calibration_points(std::int64_t campaign_id,
                                                   std::size_t step_index) const;

  /// Stores a coefficient set (a new version; older ones stay for the record).
  /// \throws std::invalid_argument for a set without each axis once or with a non-finite value.
  void add_coefficients(const CoefficientSet& set);
  /// The latest set of this kind for an IMU, if any.
  std::optional<CoefficientSet> latest_coefficients(const std::string& imu_serial,
                                                    CoefficientKind kind) const;
  /// The set stored as `id`, if any.
  std::optional<CoefficientSet> coefficient_set(std::int64_t id) const;
  /// The sets a campaign fitted, in the order they were stored.
  std::vector<CoefficientSet> campaign_coefficients(std::int64_t campaign_id) const;

  /// Appends an event.
  void add_event(std::int64_t campaign_id, double bench_time_s, const std::string& kind,
                 const std::string& message);
  /// A campaign's events, oldest first.
  std::vector<EventRecord> events(std::int64_t campaign_id) const;

  /// Appends monitor records (the bench's state minute by minute), in one transaction.
  void add_monitor(std::int64_t campaign_id, std::span<const MonitorRecord> records);
  /// A campaign's monitor log, in the order it was written.
  std::vector<MonitorRecord> monitor(std::int64_t campaign_id) const;

  /// The store's connection, for the tables of the daemon's queue on the same file
  /// (bench/daemon/queue.hpp).
  store::Database& database() noexcept { return db_; }

 private:
  store::Database db_;
  int opened_version_ = 0;
};

/// The compensation the latest stored sets of an IMU make (to_compensation of each kind's
/// latest_coefficients): what a campaign applies, and what its report shows it with.
alignment::ImuCompensation latest_compensation(const Store& store, const std::string& imu_serial);

}  // namespace procedures
