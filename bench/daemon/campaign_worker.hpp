#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "bench/campaign_session.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "bench/daemon/queue.hpp"
#include "procedures/runner.hpp"

namespace bench::daemon {

/// A number in the daemon's JSON (status, results, events): NaN, not known, is null.
nlohmann::json json_number(double v);

/// Runs the daemon's queue, one campaign at a time, on its own thread: the bench's operations
/// are blocking waits on the bench clock, so they cannot share the control API's event loop.
/// The thread owns everything a campaign runs on (the devices, the runner, a store connection);
/// other threads see a status snapshot and pass pause, resume and abort through RunControl.
///
/// At start it finishes the entry left reporting (its report written, its campaign never run
/// again) or resumes the one left running (after a crash or a stop), then takes the queued ones
/// in submission order. Each campaign ends with its report in DATA_DIR/reports/cID/ and, when
/// configured, the notification command. An entry that cannot be loaded, or that took benchd
/// down at each of its last max_entry_starts starts, is ended with the reason.
class CampaignWorker {
 public:
  /// \param bench  the bench config, loaded (the daemon refused to start without one)
  CampaignWorker(const DaemonConfig& config, devices::config::BenchConfig bench);
  /// Stops the campaign at its next wait (it stays resumable) and joins the thread.
  ~CampaignWorker();
  CampaignWorker(const CampaignWorker&) = delete;
  CampaignWorker& operator=(const CampaignWorker&) = delete;

  /// Starts the thread.
  void start();
  /// Tells the thread that the queue has a new entry.
  void wake();

  /// What is running now: {"state": "idle"}, {"state": "starting"} (waiting for the bench),
  /// the campaign's status (docs/daemon.md) or {"state": "reporting"} while its report is
  /// written; a stopped queue: {"state": "stopped", "queue_stopped": why}.
  nlohmann::json status() const;
  /// Why the queue stopped (a store it cannot read or write), or empty while it runs: no new
  /// campaign is taken then until benchd is restarted.
  std::string stopped() const;
  /// The operator's requests to the running campaign; abort also ends an entry waiting for its
  /// bench. \return false when none runs (or, for resume, when it is not paused).
  bool pause();
  bool resume();
  bool abort();

 private:
  void run();
  void run_entry(const QueueEntry& entry);
  /// Opens the bench for `entry`, waiting while it cannot be opened; none when the wait ended
  /// (benchd stops, the entry was cancelled or aborted: then `aborted` is set).
  std::unique_ptr<CampaignSession> open_bench(const QueueEntry& entry, Queue& queue, bool& aborted);
  /// Closes an entry whose campaign `id` has ended (`outcome`, `message`): reporting, its report
  /// written, finished, notified. \throws the store's error when the queue cannot be written.
  void close_entry(procedures::Store& store, Queue& queue, const QueueEntry& entry, std::int64_t id,
                   const std::string& outcome, std::string message);
  /// Waits while the file BENCHD_HOLD_REPORT names exists (a test holds a report there).
  void hold_report();
  void publish(const procedures::Progress& progress, const procedures::Bench& bench);
  void notify(std::int64_t campaign, const std::string& name, const std::string& outcome,
              const std::string& message, const std::filesystem::path& report) const;

  DaemonConfig config_;
  SessionBench bench_;
  std::filesystem::path store_file_;

  mutable std::mutex mutex_;  // everything below
  std::condition_variable wake_;
  bool stopping_ = false;
  bool woken_ = false;
  bool waiting_ = false;               // an entry waits for its bench
  bool abort_wait_ = false;            // the operator aborted that entry
  std::filesystem::path hold_report_;  // BENCHD_HOLD_REPORT, empty: none
  procedures::CampaignRunner* runner_ = nullptr;
  std::unique_ptr<procedures::RunControl> control_;
  nlohmann::json status_ = {{"state", "idle"}};
  std::string stopped_;
  // The previous snapshot's frame count and bench time, for the IMU's frame rate.
  std::uint64_t last_frames_ = 0;
  double last_bench_s_ = 0.0;
  // The previous snapshot's run state, and when the campaign last became paused or suspended
  // (store::utc_now(); empty while it runs).
  procedures::RunState last_state_ = procedures::RunState::running;
  std::string held_since_utc_;

  std::thread thread_;
};

}  // namespace bench::daemon
