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
/// At start it resumes the entry left running (after a crash or a stop), then takes the queued
/// ones in submission order. Each campaign ends with its report in DATA_DIR/reports/cID/ and,
/// when configured, the notification command.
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

  /// What is running now: {"state": "idle"} or the campaign's status (docs/daemon.md); a
  /// stopped queue: {"state": "stopped", "queue_stopped": why}.
  nlohmann::json status() const;
  /// Why the queue stopped (a store it cannot read or write), or empty while it runs: no new
  /// campaign is taken then until benchd is restarted.
  std::string stopped() const;
  /// The operator's requests to the running campaign. \return false when none runs (or, for
  /// resume, when it is not paused).
  bool pause();
  bool resume();
  bool abort();

 private:
  void run();
  void run_entry(const QueueEntry& entry);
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
