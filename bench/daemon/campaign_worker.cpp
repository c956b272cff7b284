#include "bench/daemon/campaign_worker.hpp"

#include <cmath>
#include <cstdlib>
#include <optional>
#include <utility>

#include <spdlog/spdlog.h>

#include "alignment/units.hpp"
#include "bench/daemon/daemon_log.hpp"
#include "bench/daemon/notifier.hpp"
#include "devices/status.hpp"
#include "devices/text.hpp"
#include "procedures/campaign.hpp"
#include "procedures/store.hpp"

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// How long a campaign waits for a bench that cannot be opened at all (a link refused) before
// trying again (real time): after a power cut the daemon may come up before the devices.
constexpr auto bench_retry = std::chrono::seconds(5);

// A notification command that runs longer than this is killed.
constexpr auto notify_timeout = std::chrono::seconds(60);

json lifecycle(const std::optional<devices::Lifecycle>& state) {
  return state ? json(devices::to_string(*state)) : json(nullptr);
}

// An axis as the status shows it: "off" (servo off), "position", "rate", "abort" (stopped by
// the bench: holding where it stopped) or "unknown".
const char* mode_name(devices::AxisState::Mode mode, bool enabled) {
  if (!enabled) return "off";
  switch (mode) {
    case devices::AxisState::Mode::position:
      return "position";
    case devices::AxisState::Mode::rate:
      return "rate";
    case devices::AxisState::Mode::abort:
      return "abort";
    case devices::AxisState::Mode::off:
      return "off";
    case devices::AxisState::Mode::unknown:
      break;
  }
  return "unknown";
}

}  // namespace

json json_number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

CampaignWorker::CampaignWorker(const DaemonConfig& config, devices::config::BenchConfig bench)
    : config_(config),
      bench_(session_bench(std::move(bench))),
      store_file_(config.data_dir / "bench.sqlite") {
  if (const char* hold = std::getenv("BENCHD_HOLD_REPORT"); hold != nullptr && *hold != '\0') {
    hold_report_ = hold;
  }
}

CampaignWorker::~CampaignWorker() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    if (runner_ != nullptr) runner_->request_stop();
    wake_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

void CampaignWorker::start() {
  thread_ = std::thread([this] { run(); });
}

void CampaignWorker::wake() {
  const std::lock_guard lock(mutex_);
  woken_ = true;
  wake_.notify_all();
}

json CampaignWorker::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

std::string CampaignWorker::stopped() const {
  const std::lock_guard lock(mutex_);
  return stopped_;
}

bool CampaignWorker::pause() {
  const std::lock_guard lock(mutex_);
  if (!control_) return false;
  control_->pause();
  return true;
}

bool CampaignWorker::resume() {
  const std::lock_guard lock(mutex_);
  if (!control_ || !control_->pause_requested()) return false;
  control_->resume();
  return true;
}

bool CampaignWorker::abort() {
  const std::lock_guard lock(mutex_);
  if (waiting_) {
    // Waiting for a bench that cannot be opened: the entry ends without running (more).
    abort_wait_ = true;
    wake_.notify_all();
    return true;
  }
  if (!control_) return false;
  control_->abort();
  return true;
}

void CampaignWorker::run() {
  try {
    procedures::Store store(store_file_);
    Queue queue(store);
    for (;;) {
      // An entry left reporting or running (a crash, a stop) comes first, then the queue in
      // order. The listing holds no texts: the entry's own is read when it runs.
      std::optional<QueueEntry> next;
      for (const QueueEntry& e : queue.entries()) {
        if (e.state == QueueState::running || e.state == QueueState::reporting) {
          next = e;
          break;
        }
        if (e.state == QueueState::queued && !next) next = e;
      }
      if (!next) {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [this] { return woken_ || stopping_; });
        woken_ = false;
        if (stopping_) return;
        continue;
      }
      run_entry(*next);
      const std::lock_guard lock(mutex_);
      if (stopping_) return;
    }
  } catch (const std::exception& e) {
    // The queue cannot be read or written: nothing more can run, but the API still answers,
    // says why in its status and refuses submissions that would never run.
    spdlog::critical("the campaign queue stopped: {}", devices::printable(e.what()));
    const std::lock_guard lock(mutex_);
    stopped_ = e.what();
    status_ = {{"state", "stopped"}, {"queue_stopped", stopped_}, {"message", stopped_}};
  }
}

void CampaignWorker::run_entry(const QueueEntry& entry) {
  procedures::Store store(store_file_);
  Queue queue(store);
  const std::string file = devices::printable(entry.file);
  // The state the entry is in as far as this thread knows: a queued one may be cancelled by the
  // API meanwhile, and then a refusal changes nothing.
  QueueState state = entry.state;
  const auto refuse = [&](const std::string& why) {
    spdlog::error("queue entry {} ({}) not run: {}", entry.id, file, devices::printable(why));
    queue.take(entry.id, state, QueueState::finished, entry.campaign_id, why);
  };
  // Counted before anything of the entry is tried, so that a start that takes benchd down (a
  // campaign that crashes its loader) is counted too; cleared once its campaign runs.
  const std::int64_t starts = queue.count_start(entry.id);
  if (const std::optional<QueueEntry> now = queue.entry(entry.id); !now || now->state != state) {
    spdlog::info("queue entry {} ({}) was cancelled before it started", entry.id, file);
    return;
  }
  const std::optional<procedures::CampaignRecord> stored =
      entry.campaign_id != 0 ? store.campaign(entry.campaign_id) : std::nullopt;
  if (starts > max_entry_starts) {
    const std::string why =
        "benchd stopped at each of its last " + std::to_string(max_entry_starts) +
        " starts of this entry " +
        (entry.state == QueueState::reporting ? "while it wrote the report; no report"
                                              : "before its campaign ran; not started again");
    // Its campaign, left running by those crashes, ends in error with it.
    if (stored && stored->state == procedures::CampaignState::running) {
      store.add_event(stored->id, 0.0, "campaign", why);
      store.finish_campaign(stored->id, procedures::CampaignState::error, why,
                            stored->bench_duration_s, stored->wall_duration_s);
    }
    refuse(entry.state == QueueState::reporting && !entry.message.empty()
               ? entry.message + "; " + why
               : why);
    return;
  }
  // A campaign that has ended is never run again: its entry was closed against it before the
  // report, or benchd stopped between the campaign's end and that; its report is written now.
  if (entry.state == QueueState::reporting ||
      (stored && stored->state != procedures::CampaignState::running)) {
    const std::string outcome =
        stored ? procedures::to_string(stored->state) : std::string("error");
    close_entry(
        store, queue, entry, entry.campaign_id, outcome,
        entry.state == QueueState::reporting ? entry.message : (stored ? stored->message : ""));
    return;
  }
  std::optional<procedures::Campaign> campaign;
  try {
    // The texts sent with the submission, never the disk: the daemon reads no file for its
    // callers, and an edit after the submission cannot change what runs (docs/daemon.md).
    const std::optional<procedures::SourceTexts> files =
        procedures::texts_from_json(queue.text(entry.id));
    if (!files) {
      refuse("the entry was queued by an older benchd, without its files' texts; submit it again");
      return;
    }
    campaign = procedures::load_campaign(entry.file, bench_.setup, *files);
  } catch (const std::exception& e) {
    refuse(e.what());
    return;
  }

  bool aborted = false;
  std::unique_ptr<CampaignSession> session = open_bench(entry, queue, aborted);
  if (!session) {
    if (!aborted) return;  // benchd stops, or the entry was cancelled
    const std::string why = "aborted by the operator while waiting for the bench";
    spdlog::info("queue entry {} {}", entry.id, why);
    if (stored) {
      // A resumed campaign: it ends aborted, and its entry as any campaign's end does.
      store.add_event(stored->id, 0.0, "campaign", why);
      store.finish_campaign(stored->id, procedures::CampaignState::aborted, why,
                            stored->bench_duration_s, stored->wall_duration_s);
      close_entry(store, queue, entry, stored->id, "aborted", why);
    } else {
      queue.take(entry.id, state, QueueState::finished, 0, why);
    }
    return;
  }
  // Started only if it is still queued: the API may have cancelled it since it was read (its
  // own store connection), and then it stays cancelled and never starts.
  if (state == QueueState::queued) {
    if (!queue.take(entry.id, QueueState::queued, QueueState::running, 0, "")) {
      spdlog::info("queue entry {} ({}) was cancelled before it started", entry.id, file);
      return;
    }
    state = QueueState::running;
  }
  procedures::Bench& bench = session->bench();
  std::int64_t linked = entry.campaign_id;
  bool ran = false;
  procedures::CampaignRunner* started = nullptr;
  try {
    started =
        &session->start(store, *campaign, config_.data_dir, [&](const procedures::Progress& p) {
          if (!ran) {
            // Loaded, opened and running: this start did not crash.
            ran = true;
            queue.clear_starts(entry.id);
          }
          if (linked == 0 && p.campaign_id != 0) {
            linked = p.campaign_id;
            queue.set_state(entry.id, QueueState::running, linked, "");
          }
          publish(p, bench);
        });
  } catch (const std::exception& e) {
    refuse(e.what());
    return;
  }
  procedures::CampaignRunner& runner = *started;
  runner.set_suspend_policy(config_.suspend);
  runner.set_event_observer([](const std::string& kind, const std::string& message) {
    if (kind == "fault" || kind == "suspend" || message.starts_with("ERROR")) {
      spdlog::warn("{}: {}", devices::printable(kind), devices::printable(message));
    } else {
      spdlog::info("{}: {}", devices::printable(kind), devices::printable(message));
    }
  });
  {
    const std::lock_guard lock(mutex_);
    if (stopping_) return;
    control_ = std::make_unique<procedures::RunControl>();
    runner.set_control(control_.get());
    runner_ = &runner;
    last_state_ = procedures::RunState::running;
    held_since_utc_.clear();
    status_ = {{"state", "starting"}, {"queue_id", entry.id}, {"campaign", entry.name}};
  }
  spdlog::info("queue entry {}: campaign {} from {}", entry.id, devices::printable(entry.name),
               file);
  std::string outcome = "complete";
  std::string message;
  // A store that can no longer be written stops the queue once this entry is closed as far as
  // it can be: every later campaign would fail the same way.
  std::optional<procedures::StoreError> store_failure;
  try {
    runner.run();
  } catch (const procedures::Interrupted&) {
    outcome = "interrupted";
  } catch (const procedures::Aborted& e) {
    outcome = "aborted";
    message = e.what();
  } catch (const procedures::StoreError& e) {
    outcome = "error";
    message = e.what();
    if (e.unwritable()) store_failure = e;
  } catch (const std::exception& e) {
    outcome = "error";
    message = e.what();
  }
  {
    const std::lock_guard lock(mutex_);
    runner_ = nullptr;
    control_.reset();
    status_ = {{"state", "idle"}};
  }
  const std::int64_t id = runner.campaign_id();
  set_log_ids(id, 0, 0);
  if (outcome == "interrupted") {
    spdlog::info("campaign {} stopped with the daemon; it resumes at the next start", id);
    return;  // the entry stays running
  }
  if (id == 0) {  // refused before it was stored
    refuse(message);
    return;
  }
  if (store_failure) {
    try {
      close_entry(store, queue, entry, id, outcome, message);
    } catch (const std::exception& e) {
      spdlog::error("queue entry {} could not be closed: {}", entry.id,
                    devices::printable(e.what()));
      notify(id, entry.name, outcome, message,
             config_.data_dir / "reports" / ("c" + std::to_string(id)) / "report.html");
    }
    set_log_ids(0, 0, 0);
    throw *store_failure;
  }
  close_entry(store, queue, entry, id, outcome, message);
}

std::unique_ptr<CampaignSession> CampaignWorker::open_bench(const QueueEntry& entry, Queue& queue,
                                                            bool& aborted) {
  for (bool counted = true;;) {
    try {
      auto session = std::make_unique<CampaignSession>(bench_, config_.time_scale);
      const std::lock_guard lock(mutex_);
      waiting_ = false;
      // An abort that came while the bench was being opened still ends the entry.
      aborted = std::exchange(abort_wait_, false);
      return aborted ? nullptr : std::move(session);
    } catch (const std::exception& e) {
      spdlog::warn("waiting for the bench: {}", devices::printable(e.what()));
    }
    // Waiting is no crash of this entry: its start does not count while it waits (a restart
    // meanwhile counts it again).
    if (counted) queue.clear_starts(entry.id);
    counted = false;
    {
      std::unique_lock lock(mutex_);
      waiting_ = true;
      status_ = {{"state", "starting"},
                 {"queue_id", entry.id},
                 {"campaign", entry.name},
                 {"message", "waiting for the bench"}};
      // Woken too by a change of the queue (a cancel), to see it at once.
      wake_.wait_for(lock, bench_retry, [this] { return stopping_ || abort_wait_ || woken_; });
      woken_ = false;
      aborted = abort_wait_;
      const bool stop = stopping_ || abort_wait_;
      if (stop) {
        waiting_ = false;
        abort_wait_ = false;
        status_ = {{"state", "idle"}};
        if (stopping_) aborted = false;
        return nullptr;
      }
    }
    // A queued entry may be cancelled while it waits (the API's own connection).
    if (entry.state == QueueState::queued) {
      const std::optional<QueueEntry> now = queue.entry(entry.id);
      if (!now || now->state != QueueState::queued) {
        spdlog::info("queue entry {} was cancelled while it waited for the bench", entry.id);
        const std::lock_guard lock(mutex_);
        waiting_ = false;
        status_ = {{"state", "idle"}};
        return nullptr;
      }
    }
  }
}

void CampaignWorker::close_entry(procedures::Store& store, Queue& queue, const QueueEntry& entry,
                                 std::int64_t id, const std::string& outcome, std::string message) {
  set_log_ids(id, 0, 0);
  // Closed against its campaign first: from here on a restart writes the report and never runs
  // the campaign again.
  queue.set_state(entry.id, QueueState::reporting, id, message);
  {
    const std::lock_guard lock(mutex_);
    status_ = {{"state", "reporting"},
               {"queue_id", entry.id},
               {"campaign", entry.name},
               {"campaign_id", id},
               {"outcome", outcome}};
  }
  const fs::path report_dir = config_.data_dir / "reports" / ("c" + std::to_string(id));
  hold_report();
  try {
    write_campaign_report(bench_.setup, store, id, nullptr, config_.data_dir, report_dir);
  } catch (const std::exception& e) {
    spdlog::error("the report of campaign {} could not be written: {}", id,
                  devices::printable(e.what()));
    message += (message.empty() ? "" : "; ") + std::string("no report: ") + e.what();
  }
  {
    const std::lock_guard lock(mutex_);
    status_ = {{"state", "idle"}};
  }
  queue.set_state(entry.id, QueueState::finished, id, message);
  spdlog::info("campaign {} {}{}{}; report {}", id, outcome, message.empty() ? "" : ": ",
               devices::printable(message),
               devices::printable((report_dir / "report.html").string()));
  notify(id, entry.name, outcome, message, report_dir / "report.html");
  set_log_ids(0, 0, 0);
}

void CampaignWorker::hold_report() {
  if (hold_report_.empty()) return;
  std::unique_lock lock(mutex_);
  while (!stopping_ && fs::exists(hold_report_))
    wake_.wait_for(lock, std::chrono::milliseconds(20));
}

void CampaignWorker::publish(const procedures::Progress& p, const procedures::Bench& bench) {
  const procedures::BenchReadings r = bench.readings();
  const std::size_t step = std::min(p.step_index + 1, p.step_count);
  const std::size_t trial = std::min(p.step_units_done + 1, p.step_units_total);
  set_log_ids(p.campaign_id, static_cast<std::int64_t>(step), static_cast<std::int64_t>(trial));
  json turntable = {{"state", lifecycle(r.turntable_lifecycle)}};
  if (r.turntable) {
    json angles = json::array();
    json modes = json::array();
    json moving = json::array();
    for (const devices::AxisState& a : r.turntable->axes) {
      angles.push_back(a.angle_rad / alignment::deg);
      modes.push_back(mode_name(a.mode, a.enabled));
      moving.push_back(a.moving);
    }
    turntable["angles_deg"] = angles;
    turntable["modes"] = modes;
    turntable["moving"] = moving;
  }
  json chamber = {{"state", lifecycle(r.chamber_lifecycle)}};
  if (r.chamber) {
    chamber["air_c"] = json_number(r.chamber->air_temp_c);
    chamber["set_point_c"] = json_number(r.chamber->set_point_c);
  }
  json accel_error = json::array();
  for (const double a : r.window_accel_error_mps2)
    accel_error.push_back(json_number(a / (1e-3 * alignment::g0)));
  const std::lock_guard lock(mutex_);
  // When the campaign last became paused or suspended, kept across the snapshots of that hold.
  if (p.state == procedures::RunState::running) {
    held_since_utc_.clear();
  } else if (p.state != last_state_ || held_since_utc_.empty()) {
    held_since_utc_ = procedures::store::utc_now();
  }
  last_state_ = p.state;
  const double dt = r.bench_time_s - last_bench_s_;
  const double rate = dt > 0.0 && r.imu.decode.frames >= last_frames_
                          ? static_cast<double>(r.imu.decode.frames - last_frames_) / dt
                          : std::numeric_limits<double>::quiet_NaN();
  last_frames_ = r.imu.decode.frames;
  last_bench_s_ = r.bench_time_s;
  const json queue_id = status_.value("queue_id", json(nullptr));
  const json name = status_.value("campaign", json(nullptr));
  status_ = {
      {"state", procedures::to_string(p.state)},
      {"queue_id", queue_id},
      {"campaign", name},
      {"campaign_id", p.campaign_id},
      {"step",
       {{"number", step}, {"count", p.step_count}, {"name", p.step_name}, {"kind", p.step_kind}}},
      {"trial", {{"number", trial}, {"count", p.step_units_total}}},
      {"progress",
       {{"units_done", p.units_done},
        {"units_total", p.units_total},
        {"fraction", p.units_total > 0
                         ? static_cast<double>(p.units_done) / static_cast<double>(p.units_total)
                         : 0.0},
        {"bench_s", p.bench_s},
        {"wall_s", p.wall_s},
        {"remaining_bench_s", p.remaining_bench_s},
        {"eta_s", json_number(p.eta_wall_s)}}},
      {"suspension",
       {{"cause", p.suspension},
        {"count", p.suspensions},
        {"since_utc", held_since_utc_.empty() ? json(nullptr) : json(held_since_utc_)}}},
      {"window", {{"recording", r.recording}, {"accel_error_mg", accel_error}}},
      {"devices",
       {{"turntable", turntable},
        {"chamber", chamber},
        {"power", {{"state", lifecycle(r.power_lifecycle)}}}}},
      {"imu",
       {{"powered", r.imu_powered},
        {"temp_c", json_number(r.imu_temp_c)},
        {"frame_rate_hz", json_number(rate)},
        {"frames", r.imu.decode.frames},
        {"samples", r.imu.decode.samples},
        {"lost_samples", r.imu.decode.lost_samples},
        {"crc_errors", r.imu.decode.crc_errors},
        {"malformed_frames", r.imu.decode.malformed_frames},
        {"queue_overflows", r.imu.queue_overflows}}},
      {"bench_time_s", r.bench_time_s}};
}

void CampaignWorker::notify(std::int64_t campaign, const std::string& name,
                            const std::string& outcome, const std::string& message,
                            const fs::path& report) const {
  if (config_.notify.empty()) return;
  const int rc = run_notification(config_.notify,
                                  {{"BENCH_CAMPAIGN_ID", std::to_string(campaign)},
                                   {"BENCH_CAMPAIGN_NAME", name},
                                   {"BENCH_OUTCOME", outcome},
                                   {"BENCH_MESSAGE", message},
                                   {"BENCH_REPORT", report.string()}},
                                  notify_timeout);
  if (rc == 0) {
    spdlog::info("notification sent");
  } else {
    spdlog::error("the notification command failed (exit status {})", rc);
  }
}

}  // namespace bench::daemon
