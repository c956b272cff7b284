#include "bench/daemon/campaign_worker.hpp"

#include <cmath>
#include <optional>
#include <utility>

#include <spdlog/spdlog.h>

#include "alignment/units.hpp"
#include "bench/daemon/daemon_log.hpp"
#include "bench/daemon/notifier.hpp"
#include "devices/status.hpp"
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
      store_file_(config.data_dir / "bench.sqlite") {}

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
  if (!control_) return false;
  control_->abort();
  return true;
}

void CampaignWorker::run() {
  try {
    procedures::Store store(store_file_);
    Queue queue(store);
    for (;;) {
      // An entry left running (a crash, a stop) comes first, then the queue in order.
      std::optional<QueueEntry> next;
      for (const QueueEntry& e : queue.entries()) {
        if (e.state == QueueState::running) {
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
    spdlog::critical("the campaign queue stopped: {}", e.what());
    const std::lock_guard lock(mutex_);
    stopped_ = e.what();
    status_ = {{"state", "stopped"}, {"queue_stopped", stopped_}, {"message", stopped_}};
  }
}

void CampaignWorker::run_entry(const QueueEntry& entry) {
  procedures::Store store(store_file_);
  Queue queue(store);
  // Started only if it is still queued: the API may have cancelled it since it was read (its
  // own store connection), and then it stays cancelled and never starts.
  if (entry.state == QueueState::queued &&
      !queue.take(entry.id, QueueState::queued, QueueState::running, 0, "")) {
    spdlog::info("queue entry {} ({}) was cancelled before it started", entry.id, entry.file);
    return;
  }
  const auto refuse = [&](const std::string& why) {
    spdlog::error("queue entry {} ({}) not run: {}", entry.id, entry.file, why);
    queue.set_state(entry.id, QueueState::finished, entry.campaign_id, why);
  };
  std::optional<procedures::Campaign> campaign;
  try {
    // The texts sent with the submission, never the disk: the daemon reads no file for its
    // callers, and an edit after the submission cannot change what runs (docs/daemon.md).
    const std::optional<procedures::SourceTexts> files = procedures::texts_from_json(entry.text);
    if (!files) {
      refuse("the entry was queued by an older benchd, without its files' texts; submit it again");
      return;
    }
    campaign = procedures::load_campaign(entry.file, bench_.setup, *files);
  } catch (const std::exception& e) {
    refuse(e.what());
    return;
  }

  std::unique_ptr<CampaignSession> session;
  while (!session) {
    try {
      session = std::make_unique<CampaignSession>(bench_, config_.time_scale);
    } catch (const std::exception& e) {
      spdlog::warn("waiting for the bench: {}", e.what());
      std::unique_lock lock(mutex_);
      status_ = {{"state", "starting"},
                 {"queue_id", entry.id},
                 {"campaign", entry.name},
                 {"message", std::string("waiting for the bench: ") + e.what()}};
      if (wake_.wait_for(lock, bench_retry, [this] { return stopping_; })) return;
    }
  }
  procedures::Bench& bench = session->bench();
  std::int64_t linked = entry.campaign_id;
  procedures::CampaignRunner& runner =
      session->start(store, *campaign, config_.data_dir, [&](const procedures::Progress& p) {
        if (linked == 0 && p.campaign_id != 0) {
          linked = p.campaign_id;
          queue.set_state(entry.id, QueueState::running, linked, "");
        }
        publish(p, bench);
      });
  runner.set_suspend_policy(config_.suspend);
  runner.set_event_observer([](const std::string& kind, const std::string& message) {
    if (kind == "fault" || kind == "suspend" || message.starts_with("ERROR")) {
      spdlog::warn("{}: {}", kind, message);
    } else {
      spdlog::info("{}: {}", kind, message);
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
  spdlog::info("queue entry {}: campaign {} from {}", entry.id, entry.name, entry.file);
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
  const fs::path report_dir = config_.data_dir / "reports" / ("c" + std::to_string(id));
  try {
    session->write_report(store, report_dir);
  } catch (const std::exception& e) {
    spdlog::error("the report of campaign {} could not be written: {}", id, e.what());
    message += (message.empty() ? "" : "; ") + std::string("no report: ") + e.what();
  }
  if (store_failure) {
    try {
      queue.set_state(entry.id, QueueState::finished, id, message);
    } catch (const std::exception& e) {
      spdlog::error("queue entry {} could not be closed: {}", entry.id, e.what());
    }
    notify(id, entry.name, outcome, message, report_dir / "report.html");
    set_log_ids(0, 0, 0);
    throw *store_failure;
  }
  queue.set_state(entry.id, QueueState::finished, id, message);
  spdlog::info("campaign {} {}{}{}; report {}", id, outcome, message.empty() ? "" : ": ", message,
               (report_dir / "report.html").string());
  notify(id, entry.name, outcome, message, report_dir / "report.html");
  set_log_ids(0, 0, 0);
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
