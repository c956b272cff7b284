#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "procedures/bench.hpp"
#include "procedures/calibration.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"
#include "procedures/store.hpp"

namespace procedures {

/// What a running campaign is doing.
enum class RunState { running, paused, suspended };
/// "running", "paused" or "suspended".
const char* to_string(RunState state) noexcept;

/// Where a running campaign is, for a progress display.
struct Progress {
  std::int64_t campaign_id = 0;
  std::size_t step_index = 0;  ///< 0-based
  std::size_t step_count = 0;
  std::string step_name;
  std::string step_kind;
  std::size_t units_done = 0;  ///< trials and calibration records committed (all steps)
  std::size_t units_total = 0;
  std::size_t step_units_done = 0;  ///< of the current step
  std::size_t step_units_total = 0;
  RunState state = RunState::running;
  std::string suspension;          ///< why it is suspended (the fault), or paused
  std::size_t suspensions = 0;     ///< suspensions so far in this run
  double bench_s = 0.0;            ///< bench-clock time this run has spent
  double wall_s = 0.0;             ///< real time this run has spent
  double remaining_bench_s = 0.0;  ///< estimate, from the plan
  /// Estimated real time to the end at this run's pace so far; NaN before there is a pace.
  double eta_wall_s = 0.0;
};

/// The campaign was stopped on request (SIGINT): the bench was made safe and the campaign stays
/// resumable.
class Interrupted : public std::runtime_error {
 public:
  Interrupted() : std::runtime_error("interrupted: the campaign can be resumed") {}
};

/// The operator stopped the campaign (`bench abort`): the bench was made safe and the campaign
/// ended in state aborted.
class Aborted : public std::runtime_error {
 public:
  Aborted() : std::runtime_error("aborted by the operator") {}
};

/// The data folder has too little free space for what the campaign records next (the estimate
/// of free_space_needed()): a cause to suspend, like a device fault, that clears when space
/// returns.
class DiskSpaceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The most one unit (trial, record) of a step writes to its recording [bytes]: the IMU's rate x
/// the bytes a sample takes in a candump log x the recorded window; 0 for a step that records
/// nothing. Before a unit starts the runner wants half again this, plus its reserve, free in
/// the data folder (docs/running-campaigns.md "Free space"), the reserve being
/// SuspendPolicy::min_free_bytes.
std::uint64_t recording_bytes(const Step& step, const BenchSetup& bench);

/// The raw recording of one attempt at a unit (trial or record) of a campaign's step:
/// DIR/recordings/cID-STEP-UUU-aN.log (docs/recording-format.md).
std::filesystem::path recording_file(const std::filesystem::path& dir, std::int64_t campaign_id,
                                     const std::string& step_name, std::size_t unit,
                                     std::size_t attempt);
/// The recording of a unit's last attempt, not marked interrupted (the runner renames an
/// interrupted one NAME.interrupted.log and starts a new attempt): for a committed unit, the
/// one its results came from. Empty when there is none.
std::filesystem::path last_recording(const std::filesystem::path& dir, std::int64_t campaign_id,
                                     const std::string& step_name, std::size_t unit);

/// The operator's requests to a running campaign, from any thread (the daemon's control API).
class RunControl {
 public:
  /// Asks for a pause: at its next wait the runner makes the bench safe and holds.
  void pause();
  /// Lets a paused campaign go on (it repeats the interrupted trial).
  void resume();
  /// Asks for an abort: the bench is made safe and the campaign ends aborted.
  void abort();
  bool pause_requested() const;
  bool abort_requested() const;
  /// Blocks until a request changes or `timeout` (real time) has passed.
  void wait(std::chrono::milliseconds timeout);

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool pause_ = false;
  bool abort_ = false;
};

/// How a campaign rides through a fault (bluesky's suspenders): a device that stops answering
/// or reports a fault, or an IMU stream that stops. The runner makes the bench safe, records the
/// interrupted trial as ERROR (its recording kept and marked), probes the devices every probe_s,
/// and once the fault has been clear for clear_s repeats the trial (a cold start re-soaks).
/// Disabled, a fault ends the campaign in error (bench run).
struct SuspendPolicy {
  bool enabled = false;
  double clear_s = 60.0;  ///< the fault must stay clear this long (bench clock)
  double probe_s = 5.0;   ///< how often a suspended bench probes its devices
  /// Repeats of one trial (or record) after a fault: one interrupted once more ends the
  /// campaign in error, whatever else the night brings.
  std::size_t max_retries = 3;
  double max_suspended_s = 4.0 * 3600.0;  ///< one suspension longer than this: error
  /// Free space kept in the data folder beyond every recording's needs, for the store, its log
  /// and the report: a unit does not start, and a running one is interrupted, with less
  /// (suspended, or the campaign ends in error when disabled).
  std::uint64_t min_free_bytes = std::uint64_t{64} << 20;
};

/// Runs a campaign on a bench, committing every trial, calibration record and step to the
/// store as it finishes, so that a run killed at any moment resumes where it stopped: a
/// finished trial is never redone, an unfinished one is redone from its start (a cold start
/// re-soaks).
class CampaignRunner {
 public:
  using ProgressFn = std::function<void(const Progress&)>;

  /// A later run of the same campaign file on the same bench config resumes this one if it did
  /// not finish, and only if every file either read is as it was (stored_text()); else the
  /// unfinished run ends in error, naming the file that changed.
  /// \param dir   where the recordings go (DIR/recordings/)
  CampaignRunner(Bench& bench, Store& store, Campaign campaign, std::filesystem::path dir,
                 ProgressFn progress = {});

  /// Stops the run at the bench's next wait (from a signal handler's thread: atomic).
  void request_stop() noexcept { stop_ = true; }
  /// Takes the operator's pause, resume and abort from `control` (which must outlive the run).
  void set_control(RunControl* control) noexcept { control_ = control; }
  /// Rides through faults by this policy instead of ending in error.
  void set_suspend_policy(const SuspendPolicy& policy) { policy_ = policy; }
  /// The software running it (bench::version_text()), stored with a campaign it creates; a
  /// resume by another version keeps the creator's and names itself in the resumed event.
  void set_software_version(std::string version) { software_version_ = std::move(version); }
  /// Called with every event as it is stored (a daemon's log), on the runner's thread.
  void set_event_observer(
      std::function<void(const std::string& kind, const std::string& message)> observer) {
    observer_ = std::move(observer);
  }

  /// Runs the campaign, or resumes its unfinished run; returns the campaign id. A fault ends
  /// the campaign in state error (stored, with the event) and is rethrown, whatever else fails
  /// on the way out (added to the message); Interrupted leaves it running, to be resumed.
  /// \throws StoreError when the store cannot take the campaign's end (its message has the
  /// cause the campaign was ending on).
  std::int64_t run();

  /// The campaign as it runs: with the calibrations it needs put first.
  const Campaign& campaign() const noexcept { return campaign_; }
  /// Its id in the store once run() has opened it (0 before, or when it was refused).
  std::int64_t campaign_id() const noexcept { return id_; }

 private:
  std::int64_t open_campaign();
  void run_step(std::size_t index);
  // run_step() through pauses and suspensions: the step is run again (it resumes at its
  // first unit not committed) until it ends.
  void run_step_held(std::size_t index);
  void hold_paused(std::size_t index);
  void suspend(std::size_t index, const std::string& cause);
  // The unit (trial, record) of a step that was interrupted: its last recording is renamed
  // *.interrupted.log and an event says so.
  void mark_interrupted(std::size_t index);
  void check_abort() const;
  // Throws DiskSpaceError when the data folder has less free space than the next unit of the
  // step needs (whole: true) or than the reserve alone (a unit already recording).
  void check_space(std::size_t index, bool whole);
  // The parts of every way out (the log committed, the bench safe, an interrupted recording
  // marked), each tried on its own: what fails is returned ("; ..."), never thrown, so that no
  // failure keeps a campaign from its end. A failure that is `cause` again is left out.
  std::string stop_safely(const std::string& cause) noexcept;
  void run_series(std::size_t index, const SeriesStep& series);
  void run_align(std::size_t index, const AlignStep& step);
  CalibrationRecords calibration_records(std::size_t index);
  void store_trial(std::size_t index, TrialRecord trial);
  // Stores a calibration step's fitted set as this campaign's, with its event ("WHAT
  // coefficients stored for IMU ...").
  void store_fit(CoefficientSet set, const std::string& what);
  // Commits the buffered monitor log (then each event follows the log before it).
  void event(const std::string& kind, const std::string& message);
  void flush_log();
  void report_progress(bool force);
  alignment::ImuCompensation coefficients() const;
  /// The verdicts of step `index`'s series, one per compensation set (none for other kinds).
  std::vector<Outcome> verdicts(std::size_t index) const;
  std::filesystem::path recording(std::size_t step, std::size_t unit) const;
  std::filesystem::path recording_name(std::size_t step, std::size_t unit,
                                       std::size_t attempt) const;
  // "NAME trial i of n" (or record) for the step's first unit not committed.
  std::string unit_name(std::size_t index) const;

  Bench& bench_;
  Store& store_;
  Campaign campaign_;
  std::string text_;
  std::filesystem::path dir_;
  ProgressFn progress_;
  std::string software_version_;
  std::atomic<bool> stop_{false};
  RunControl* control_ = nullptr;
  SuspendPolicy policy_;
  double space_checked_s_ = -1e300;  // bench time of the last check during a wait
  std::function<void(const std::string&, const std::string&)> observer_;
  RunState state_ = RunState::running;
  std::string suspension_;
  std::size_t suspensions_ = 0;
  // The unit (step, unit index) the last suspension interrupted, and how often in a row.
  std::pair<std::size_t, std::size_t> suspended_unit_{static_cast<std::size_t>(-1), 0};
  std::size_t unit_suspensions_ = 0;
  std::int64_t id_ = 0;
  Plan plan_;
  // Monitor records not yet committed: they go in batches of log_batch (a crash loses at most
  // those minutes of the log, never a result), and before every event.
  static constexpr std::size_t log_batch = 10;
  std::vector<MonitorRecord> log_;
  std::size_t step_ = 0;
  std::size_t units_done_ = 0;
  double bench_start_s_ = 0.0;
  std::chrono::steady_clock::time_point wall_start_;
  std::chrono::steady_clock::time_point last_progress_;
};

}  // namespace procedures
