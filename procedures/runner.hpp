#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "procedures/bench.hpp"
#include "procedures/calibration.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"
#include "procedures/store.hpp"

namespace procedures {

/// Where a running campaign is, for a progress display.
struct Progress {
  std::int64_t campaign_id = 0;
  std::size_t step_index = 0;  ///< 0-based
  std::size_t step_count = 0;
  std::string step_name;
  std::string step_kind;
  std::size_t units_done = 0;  ///< trials and calibration records committed (all steps)
  std::size_t units_total = 0;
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

/// Runs a campaign on a bench, committing every trial, calibration record and step to the
/// store as it finishes, so that a run killed at any moment resumes where it stopped: a
/// finished trial is never redone, an unfinished one is redone from its start (a cold start
/// re-soaks).
class CampaignRunner {
 public:
  using ProgressFn = std::function<void(const Progress&)>;

  /// \param text  the campaign file's text: a later run of the same text on the same bench
  ///              config resumes this one if it did not finish
  /// \param dir   where the recordings go (DIR/recordings/)
  CampaignRunner(Bench& bench, Store& store, Campaign campaign, std::string text,
                 std::filesystem::path dir, ProgressFn progress = {});

  /// Stops the run at the bench's next wait (from a signal handler's thread: atomic).
  void request_stop() noexcept { stop_ = true; }

  /// Runs the campaign, or resumes its unfinished run; returns the campaign id. A fault ends
  /// the campaign in state error (stored, with the event) and is rethrown; Interrupted leaves
  /// it running, to be resumed.
  std::int64_t run();

  /// The campaign as it runs: with the calibrations it needs put first.
  const Campaign& campaign() const noexcept { return campaign_; }
  /// Its id in the store once run() has opened it (0 before, or when it was refused).
  std::int64_t campaign_id() const noexcept { return id_; }

 private:
  std::int64_t open_campaign();
  void run_step(std::size_t index);
  void run_series(std::size_t index, const SeriesStep& series);
  void run_align(std::size_t index, const AlignStep& step);
  CalibrationRecords calibration_records(std::size_t index);
  void store_trial(std::size_t index, TrialRecord trial);
  // Commits the buffered monitor log (then each event follows the log before it).
  void event(const std::string& kind, const std::string& message);
  void flush_log();
  // Stops the bench's calls into the runner, the log committed.
  void detach();
  void report_progress(bool force);
  alignment::AccelCompensation coefficients() const;
  std::filesystem::path recording(std::size_t step, std::size_t unit) const;

  Bench& bench_;
  Store& store_;
  Campaign campaign_;
  std::string text_;
  std::filesystem::path dir_;
  ProgressFn progress_;
  std::atomic<bool> stop_{false};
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
