#include "procedures/runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>

#include "alignment/units.hpp"
#include "devices/imu_framing.hpp"
#include "devices/input_error.hpp"
#include "devices/status.hpp"
#include "procedures/characterisation.hpp"
#include "procedures/store/coefficient_files.hpp"
#include "procedures/store/runner_lock.hpp"
#include "procedures/trial.hpp"
#include "procedures/verdict.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;

// A trial whose data failed (losses, CRC errors) is repeated this many times in all before its
// ERROR is stored: a glitch is repeated away, a broken link does not loop for ever.
constexpr std::size_t max_attempts = 3;

// The progress display is refreshed at most this often (real time).
constexpr auto progress_period = std::chrono::milliseconds(500);

// A paused bench is probed this often (real time): the turntable's watchdog is fed and the
// IMU's queue drained.
constexpr auto pause_probe_period = std::chrono::milliseconds(200);

// The operator's pause, thrown from the bench's monitor to leave the wait it is in. Not a
// std::exception: nothing between the monitor and the runner may take it for a fault.
struct PauseRequest {};

// A running unit checks the free space at most this often (bench time): a cheap statvfs, but
// waits call the monitor every 0.5 s.
constexpr double space_check_period_s = 10.0;

// A sample's bytes in a candump log, at most: per frame one line of 19 (the time stamp, ten
// digits of seconds) + 1 + 16 (the interface, IFNAMSIZ) + 1 + 8 (an extended id) + 3 ("##" and
// the FD flags) + 1 (the newline) = 49 bytes, plus two hex digits per data byte. FD framing (one
// 32-byte frame): 113 bytes; classic (four 8-byte frames): 260. The simulator's FD logs measure
// 97 bytes a sample.
std::uint64_t sample_log_bytes(const devices::ImuFraming& framing) {
  constexpr std::uint64_t line = 49;
  const std::uint64_t frames = framing.fd ? 1 : devices::imu_sample_bytes / 8;
  return frames * line + 2 * devices::imu_sample_bytes;
}

// The longest window one unit of a step records [s] (bench time).
double recorded_s(const Step& step, const BenchSetup& bench) {
  if (const auto* a = std::get_if<AlignStep>(&step)) return a->align.duration_s;
  if (const auto* s = std::get_if<SeriesStep>(&step)) return s->align.duration_s;
  if (const auto* s = std::get_if<SlopeCalibrationStep>(&step)) {
    return std::max(s->record_s, s->restart_record_s);
  }
  if (const auto* m = std::get_if<MultipositionCalibrationStep>(&step)) return m->dwell_s;
  if (const auto* r = std::get_if<RateCalibrationStep>(&step)) {
    return static_cast<double>(r->revolutions) * 360.0 / r->rate_dps;
  }
  if (const auto* r = std::get_if<StaticRecordStep>(&step)) return r->duration_s;
  if (const auto* t = std::get_if<TemperatureCalibrationStep>(&step)) {
    // A record is the ramp from the last set point, the wait until stable, and the dwell.
    const devices::ChamberLimits& l = bench.chamber_limits;
    const double stable_s = std::chrono::duration<double>(l.stable_time).count();
    double longest = 0.0;
    double from = t->ambient_c;
    for (const double to : t->profile_c) {
      const double ramp_s =
          l.max_ramp_c_per_min > 0.0 ? std::abs(to - from) / (l.max_ramp_c_per_min / 60.0) : 0.0;
      longest = std::max(longest, ramp_s + stable_s + t->dwell_s);
      from = to;
    }
    return longest;
  }
  return 0.0;  // a soak records nothing
}

// "12.3 MB".
std::string megabytes(std::uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f MB", static_cast<double>(bytes) / 1e6);
  return text;
}

// A recording kept after its unit was interrupted: NAME.interrupted.log.
fs::path interrupted_name(const fs::path& file) {
  return file.parent_path() / (file.stem().string() + ".interrupted.log");
}

// A step's row, with what its report takes from the campaign file (docs/store.md): a series'
// or align step's table, start and compensation list, a slope calibration's cross-validation
// inputs. (Index and trial count are the caller's.)
StepRecord step_record(const Step& step) {
  StepRecord s;
  s.name = step_name(step);
  s.kind = step_kind(step);
  if (const auto* series = std::get_if<SeriesStep>(&step)) {
    // The loader may leave `table` empty for its default, the step's name.
    s.table = series->table.empty() ? s.name : series->table;
    s.start = series->start;
    s.compensation = series->compensation;
  } else if (const auto* align = std::get_if<AlignStep>(&step)) {
    s.table = s.name;
    s.compensation = align->compensation;
  } else if (const auto* slope = std::get_if<SlopeCalibrationStep>(&step)) {
    s.position_deg[0] = slope->position.outer_rad / alignment::deg;
    s.position_deg[1] = slope->position.middle_rad / alignment::deg;
    s.position_deg[2] = slope->position.inner_rad / alignment::deg;
    s.temperatures_c = slope->temperatures_c;
    s.starts_per_temperature = slope->starts_per_temperature;
    s.record_s = slope->record_s;
  } else if (const auto* record = std::get_if<StaticRecordStep>(&step)) {
    s.start = record->start;
    s.position_deg[0] = record->position.outer_rad / alignment::deg;
    s.position_deg[1] = record->position.middle_rad / alignment::deg;
    s.position_deg[2] = record->position.inner_rad / alignment::deg;
    s.record_s = record->duration_s;
  }
  return s;
}

}  // namespace

std::uint64_t recording_bytes(const Step& step, const BenchSetup& bench) {
  const double seconds = recorded_s(step, bench);
  if (!(seconds > 0.0)) return 0;
  const double samples = std::ceil(seconds * bench.imu.rate_hz) + 1.0;
  return static_cast<std::uint64_t>(samples) * sample_log_bytes(bench.imu.framing);
}

const char* to_string(RunState state) noexcept {
  switch (state) {
    case RunState::running:
      return "running";
    case RunState::paused:
      return "paused";
    case RunState::suspended:
      return "suspended";
  }
  return "?";
}

void RunControl::pause() {
  const std::lock_guard lock(mutex_);
  pause_ = true;
  changed_.notify_all();
}

void RunControl::resume() {
  const std::lock_guard lock(mutex_);
  pause_ = false;
  changed_.notify_all();
}

void RunControl::abort() {
  const std::lock_guard lock(mutex_);
  abort_ = true;
  changed_.notify_all();
}

bool RunControl::pause_requested() const {
  const std::lock_guard lock(mutex_);
  return pause_;
}

bool RunControl::abort_requested() const {
  const std::lock_guard lock(mutex_);
  return abort_;
}

void RunControl::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  const bool pause = pause_;
  const bool abort = abort_;
  changed_.wait_for(lock, timeout, [&] { return pause_ != pause || abort_ != abort; });
}

CampaignRunner::CampaignRunner(Bench& bench, Store& store, Campaign campaign, fs::path dir,
                               ProgressFn progress)
    : bench_(bench),
      store_(store),
      campaign_(std::move(campaign)),
      text_(stored_text(campaign_, bench_.config())),
      dir_(std::move(dir)),
      progress_(std::move(progress)) {}

std::int64_t CampaignRunner::open_campaign() {
  const std::string& serial = bench_.config().imu.serial;
  const std::optional<CampaignRecord> unfinished =
      store_.unfinished(campaign_.file.string(), bench_.config().file);
  // The unfinished run cannot go on: it ends in error (so it is not left running for ever), and
  // the refusal names why.
  const auto refuse_resume = [&](const std::string& file, const std::string& why) {
    id_ = unfinished->id;
    const std::string message = file + ": " + why;
    event("campaign", "not resumed: " + message);
    store_.finish_campaign(id_, CampaignState::error, "not resumed: " + message, 0.0, 0.0);
    throw devices::InputError(file, "", why);
  };
  if (unfinished) {
    if (const auto changed = changed_file(unfinished->text, text_, campaign_.file.string())) {
      refuse_resume(*changed,
                    "changed since its unfinished run (campaign " + std::to_string(unfinished->id) +
                        ") started; that run ends in error, and the next run starts afresh");
    }
    // Expand the calibrations as the interrupted run did: a kind it calibrated first (a stored
    // step of that kind that the file does not have) is taken as missing again.
    const std::vector<StepRecord> stored = store_.steps(unfinished->id);
    std::set<std::string> own;
    for (const Step& s : campaign_.steps)
      own.insert(step_name(s));
    const auto prepended = [&](CoefficientKind kind) {
      for (const StepRecord& r : stored) {
        if (own.count(r.name) == 0 &&
            (r.kind == (kind == CoefficientKind::temperature ? "calibrate-temperature"
                                                             : "calibrate-slope"))) {
          return true;
        }
      }
      return false;
    };
    campaign_ = with_calibrations(campaign_, bench_.config(), [&](CoefficientKind k) {
      return !prepended(k) && store_.latest_coefficients(serial, k).has_value();
    });
    bool same = stored.size() == campaign_.steps.size();
    for (std::size_t i = 0; same && i < stored.size(); ++i)
      same = stored[i].name == step_name(campaign_.steps[i]);
    if (!same) {
      refuse_resume(campaign_.file.string(), "its unfinished run (campaign " +
                                                 std::to_string(unfinished->id) +
                                                 ") has other steps; it cannot be resumed");
    }
    id_ = unfinished->id;
    for (const StepRecord& r : stored)
      units_done_ += r.done_trials;
    std::string resumed =
        "resumed: " + std::to_string(units_done_) + " trials and records were done";
    if (software_version_ != unfinished->software_version) {
      resumed += "; by software " + software_version_ + " (it started on " +
                 (unfinished->software_version.empty() ? std::string("an unknown version")
                                                       : unfinished->software_version) +
                 ")";
    }
    event("campaign", resumed);
    // After a crash the unit that was running left its recording half-written.
    for (const StepRecord& r : stored) {
      if (!r.done) {
        mark_interrupted(r.index);
        break;
      }
    }
    return id_;
  }

  if (campaign_.coefficients_file) {
    std::size_t imported = 0;
    const fs::path& file = *campaign_.coefficients_file;
    for (CoefficientSet set : import_coefficients(file, campaign_.files.at(file.string()))) {
      if (set.imu_serial != serial) continue;
      set.campaign_id = 0;
      store_.add_coefficients(set);
      ++imported;
    }
    if (imported == 0) {
      throw devices::InputError(campaign_.coefficients_file->string(), "",
                                "holds no coefficients for IMU " + serial);
    }
  }
  campaign_ = with_calibrations(campaign_, bench_.config(), [&](CoefficientKind k) {
    return store_.latest_coefficients(serial, k).has_value();
  });
  CampaignRecord record;
  record.name = campaign_.name;
  record.file = campaign_.file.string();
  record.text = text_;
  record.bench_file = bench_.config().file;
  record.imu_serial = serial;
  // What the report needs of the bench, as it is now (docs/store.md): it reads no file later.
  const BenchSetup& config = bench_.config();
  record.framed = true;
  record.imu_base_id = config.imu.framing.base_id;
  record.imu_extended = config.imu.framing.extended;
  record.imu_fd = config.imu.framing.fd;
  record.imu_rate_hz = config.imu.rate_hz;
  record.accuracy_deg = config.imu.heading_accuracy_deg;
  record.latitude_deg = config.latitude_rad / alignment::deg;
  record.height_m = config.height_m;
  record.software_version = software_version_;
  std::vector<StepRecord> steps;
  for (std::size_t i = 0; i < campaign_.steps.size(); ++i) {
    steps.push_back(step_record(campaign_.steps[i]));
    steps.back().index = i;
    steps.back().total_trials = units_of(campaign_.steps[i]);
  }
  id_ = store_.create_campaign(record, steps);
  event("campaign", "started on " + bench_.config().file + " with IMU " + serial);
  return id_;
}

std::int64_t CampaignRunner::run() {
  // Before the store is read for a run to resume: a second runner of the same store (bench run
  // into benchd's data folder) is refused, naming the holder, and changes nothing.
  const RunnerLock lock(store_.file());
  wall_start_ = std::chrono::steady_clock::now();
  bench_start_s_ = bench_.now_s();
  open_campaign();
  plan_ = make_plan(campaign_, bench_.config());
  bench_.set_monitor([this] {
    if (stop_) throw Interrupted();
    check_abort();
    if (control_ != nullptr && control_->pause_requested()) throw PauseRequest{};
    if (bench_.now_s() - space_checked_s_ >= space_check_period_s) {
      space_checked_s_ = bench_.now_s();
      check_space(step_, false);
    }
    report_progress(false);
  });
  bench_.set_log([this](const MonitorRecord& record) {
    log_.push_back(record);
    log_.back().step_index = step_;
    if (log_.size() >= log_batch) flush_log();
  });
  // The campaign's end stored, unless it stays resumable. A store that cannot take it (full,
  // read-only, corrupt) is the error then, with the cause it was ending on.
  const auto end = [this](CampaignState state, const std::string& message) {
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
    try {
      store_.finish_campaign(id_, state, message, bench_.now_s() - bench_start_s_, wall_s);
    } catch (const StoreError& e) {
      const std::string what = e.what();
      throw StoreError(message.starts_with(what)
                           ? message + ", so the campaign's end is not stored"
                           : what + ", so the campaign's end is not stored: " + message,
                       e.code());
    }
  };
  // An event on a way out: one the store cannot take is left out (the end says why).
  const auto last_event = [this](const std::string& kind, const std::string& message) {
    try {
      event(kind, message);
    } catch (const std::exception&) {
      log_.clear();
    }
  };
  try {
    const std::vector<StepRecord> stored = store_.steps(id_);
    for (step_ = 0; step_ < campaign_.steps.size(); ++step_) {
      if (stored[step_].done) continue;
      report_progress(true);
      event("step", "started " + step_name(campaign_.steps[step_]));
      run_step_held(step_);
      store_.finish_step(id_, step_, verdicts(step_));
      event("step", "finished " + step_name(campaign_.steps[step_]));
    }
  } catch (const Aborted& e) {
    const std::string message = e.what() + stop_safely(e.what());
    last_event("campaign", message);
    end(CampaignState::aborted, message);
    throw;
  } catch (const Interrupted& e) {
    last_event("campaign", e.what() + stop_safely(e.what()));
    throw;
  } catch (const std::exception& e) {
    const std::string message = e.what() + stop_safely(e.what());
    last_event("fault", message);
    end(CampaignState::error, message);
    throw;
  } catch (...) {
    // Nothing else is thrown on purpose; whatever it is, the campaign still ends.
    const std::string message = "an unknown error" + stop_safely("");
    last_event("fault", message);
    end(CampaignState::error, message);
    throw;
  }
  const std::string failures = stop_safely("");
  if (!failures.empty()) {
    const std::string message = "the campaign ran to its end, but" + failures.substr(1);
    last_event("fault", message);
    end(CampaignState::error, message);
    throw std::runtime_error(message);
  }
  report_progress(true);
  event("campaign", "complete");
  end(CampaignState::complete, "");
  return id_;
}

std::string CampaignRunner::stop_safely(const std::string& cause) noexcept {
  std::string failures;
  const auto part = [&](const char* what, const auto& f) noexcept {
    try {
      f();
    } catch (const std::exception& e) {
      // The cause failing again (a store that takes no writes) says nothing new.
      if (e.what() != cause) failures += std::string("; ") + what + ": " + e.what();
    } catch (...) {
      failures += std::string("; ") + what + ": an unknown error";
    }
  };
  part("the monitor log could not be stored", [this] {
    bench_.set_monitor({});
    bench_.set_log({});
    try {
      flush_log();
    } catch (...) {
      log_.clear();  // not offered to the store again
      throw;
    }
  });
  bench_.safe_stop();
  part("the interrupted recording could not be marked", [this] { mark_interrupted(step_); });
  return failures;
}

void CampaignRunner::run_step_held(std::size_t index) {
  for (;;) {
    try {
      check_space(index, true);
      bench_.start();
      run_step(index);
      return;
    } catch (const PauseRequest&) {
      hold_paused(index);
    } catch (const DiskSpaceError& e) {
      if (!policy_.enabled) throw;
      suspend(index, e.what());
    } catch (const devices::DeviceError& e) {
      if (!policy_.enabled) throw;
      suspend(index, e.what());
    } catch (const ImuStreamError& e) {
      if (!policy_.enabled) throw;
      suspend(index, e.what());
    }
  }
}

std::string CampaignRunner::unit_name(std::size_t index) const {
  const StepRecord step = store_.steps(id_).at(index);
  std::string name = step.name;
  if (step.total_trials > 0) {
    name += (step.kind == "series" || step.kind == "align" ? " trial " : " record ") +
            std::to_string(step.done_trials + 1) + " of " + std::to_string(step.total_trials);
  }
  return name;
}

void CampaignRunner::hold_paused(std::size_t index) {
  bench_.set_sink({});
  bench_.safe_stop();
  mark_interrupted(index);
  state_ = RunState::paused;
  suspension_ = "paused by the operator";
  event("pause",
        "paused by the operator, the bench made safe: " + unit_name(index) + " will be repeated");
  while (control_->pause_requested()) {
    check_abort();
    if (stop_) throw Interrupted();
    try {
      bench_.probe();
    } catch (const devices::DeviceError&) {
      // A fault while paused is met on resuming: the step's start suspends on it.
    }
    report_progress(false);
    control_->wait(pause_probe_period);
  }
  state_ = RunState::running;
  suspension_.clear();
  event("resume", "resumed by the operator: repeating " + unit_name(index));
}

void CampaignRunner::suspend(std::size_t index, const std::string& cause) {
  ++suspensions_;
  bench_.set_sink({});
  bench_.safe_stop();
  mark_interrupted(index);
  event("trial", "ERROR: " + unit_name(index) + " interrupted: " + cause);
  const std::pair<std::size_t, std::size_t> unit{index, store_.steps(id_).at(index).done_trials};
  unit_suspensions_ = unit == suspended_unit_ ? unit_suspensions_ + 1 : 1;
  suspended_unit_ = unit;
  if (unit_suspensions_ > policy_.max_retries) {
    throw std::runtime_error("gave up: " + unit_name(index) + " was interrupted " +
                             std::to_string(unit_suspensions_) + " times; the last: " + cause);
  }
  state_ = RunState::suspended;
  suspension_ = cause;
  event("suspend",
        "the bench made safe (turntable stopped, chamber to its safe set point); "
        "suspended until the fault has been clear for " +
            format_duration(policy_.clear_s));
  const double start = bench_.now_s();
  double clear_since = std::numeric_limits<double>::quiet_NaN();
  std::string last = cause;
  for (;;) {
    check_abort();
    if (stop_) throw Interrupted();
    if (bench_.now_s() - start > policy_.max_suspended_s) {
      throw std::runtime_error("suspended for more than " +
                               format_duration(policy_.max_suspended_s) + ": " + last);
    }
    bool clear = true;
    try {
      if (bench_.probe() == 0 && bench_.imu_powered()) {
        clear = false;
        last = "the IMU sends no samples";
      }
      check_space(index, true);
    } catch (const devices::DeviceError& e) {
      clear = false;
      last = e.what();
    } catch (const DiskSpaceError& e) {
      clear = false;
      last = e.what();
    }
    const double now = bench_.now_s();
    if (!clear) {
      clear_since = std::numeric_limits<double>::quiet_NaN();
      suspension_ = last;
    } else if (std::isnan(clear_since)) {
      clear_since = now;
    } else if (now - clear_since >= policy_.clear_s) {
      break;
    }
    report_progress(false);
    bench_.clock().sleep_for(std::chrono::duration_cast<devices::Clock::duration>(
        std::chrono::duration<double>(policy_.probe_s)));
  }
  state_ = RunState::running;
  suspension_.clear();
  event("resume", "the fault has been clear for " + format_duration(policy_.clear_s) + " after " +
                      format_duration(bench_.now_s() - start) + " suspended: repeating " +
                      unit_name(index));
}

void CampaignRunner::check_abort() const {
  if (control_ != nullptr && control_->abort_requested()) throw Aborted();
}

void CampaignRunner::check_space(std::size_t index, bool whole) {
  if (index >= campaign_.steps.size()) return;
  const std::uint64_t recording = recording_bytes(campaign_.steps[index], bench_.config());
  if (recording == 0 && whole) return;  // nothing recorded: a soak fills no disk
  std::error_code ec;
  const fs::space_info space = fs::space(dir_, ec);  // statvfs: f_bavail x f_frsize
  if (ec) return;                                    // not known: the writes themselves fail then
  const std::uint64_t needed = policy_.min_free_bytes + (whole ? recording + recording / 2 : 0);
  if (space.available >= needed) return;
  throw DiskSpaceError(
      "too little free space in " + dir_.string() + ": " + megabytes(space.available) +
      " available, " +
      (whole ? unit_name(index) + " needs " + megabytes(needed) + " (its recording " +
                   megabytes(recording) + " and half again, and " +
                   megabytes(policy_.min_free_bytes) + " for the store and the report)"
             : megabytes(policy_.min_free_bytes) + " kept for the store and the report"));
}

void CampaignRunner::mark_interrupted(std::size_t index) {
  if (id_ == 0 || index >= campaign_.steps.size()) return;
  const std::size_t unit = store_.steps(id_).at(index).done_trials;
  // The unit's last attempt that has a recording not yet marked. A path that cannot be looked
  // at (too long, a symlink loop) counts as absent: this runs on the ways out.
  const fs::path last = last_recording(dir_, id_, step_name(campaign_.steps[index]), unit);
  if (last.empty()) return;
  std::error_code ec;
  fs::rename(last, interrupted_name(last), ec);
  event("recording",
        last.filename().string() +
            (ec ? " is incomplete (interrupted) and could not be renamed: " + ec.message()
                : " is incomplete (interrupted): kept as " +
                      interrupted_name(last).filename().string() + ", not a result"));
}

void CampaignRunner::run_step(std::size_t index) {
  const Step& step = campaign_.steps[index];
  if (const auto* soak = std::get_if<SoakStep>(&step)) {
    if (soak->imu_power) bench_.set_imu_power(*soak->imu_power);
    if (soak->set_point_c) bench_.set_chamber(*soak->set_point_c, soak->wait_stable);
    bench_.hold(soak->duration_s);
  } else if (const auto* align = std::get_if<AlignStep>(&step)) {
    run_align(index, *align);
  } else if (const auto* series = std::get_if<SeriesStep>(&step)) {
    run_series(index, *series);
  } else if (const auto* t = std::get_if<TemperatureCalibrationStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    // Fitted over the latest accelerometer triad, which to_compensation() then applies under it.
    std::optional<alignment::SensorModel> triad;
    if (const auto latest = store_.latest_coefficients(bench_.config().imu.serial,
                                                       CoefficientKind::accelerometer_triad)) {
      triad = sensor_model(*latest, CoefficientKind::accelerometer_triad);
    }
    store_fit(calibrate_temperature(bench_, *t, triad, records), "eq. 15");
  } else if (const auto* s = std::get_if<SlopeCalibrationStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    store_fit(calibrate_slope(bench_, *s, coefficients(), records), "eq. 16");
  } else if (const auto* m = std::get_if<MultipositionCalibrationStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    store_fit(calibrate_multiposition(bench_, *m, records), "accelerometer-triad");
  } else if (const auto* r = std::get_if<RateCalibrationStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    store_fit(calibrate_rate(bench_, *r, records), "gyro-triad");
  } else if (const auto* record = std::get_if<StaticRecordStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    run_static_record(bench_, *record, records);
  }
}

void CampaignRunner::store_fit(CoefficientSet set, const std::string& what) {
  set.campaign_id = id_;
  store_.add_coefficients(set);
  event("calibration", what + " coefficients stored for IMU " + set.imu_serial);
}

void CampaignRunner::run_align(std::size_t index, const AlignStep& step) {
  if (!store_.trials(id_, index).empty()) return;
  bench_.move_to(step.position);
  TrialRecord t = record_and_align(bench_, step.align, step.compensation, step.position,
                                   recording(index, 0), coefficients(), !bench_.imu_powered());
  t.step_name = step.name;
  store_trial(index, std::move(t));
}

void CampaignRunner::run_series(std::size_t index, const SeriesStep& series) {
  // The stored trials in order: what a resumed series has done, and eq. 16's hysteresis.
  std::vector<TrialRecord> earlier = store_.trials(id_, index);
  std::set<std::size_t> done;
  for (const TrialRecord& t : earlier)
    done.insert(t.trial_index);
  const std::size_t n = series.positions.size() * series.repeats;
  for (std::size_t trial = 0; trial < n; ++trial) {
    if (done.count(trial) != 0) continue;
    check_space(index, true);
    for (std::size_t attempt = 1;; ++attempt) {
      const alignment::ImuCompensation c = coefficients();
      TrialRecord t = run_series_trial(bench_, series, trial, recording(index, trial), c,
                                       slope_was_inside(earlier, c));
      if (t.outcome == Outcome::error && attempt < max_attempts) {
        event("trial",
              series.name + " trial " + std::to_string(trial + 1) + " repeated: " + t.message);
        continue;
      }
      earlier.push_back(t);
      store_trial(index, std::move(t));
      break;
    }
  }
}

CalibrationRecords CampaignRunner::calibration_records(std::size_t index) {
  CalibrationRecords r;
  r.committed = store_.steps(id_).at(index).done_trials;
  r.done = store_.calibration_points(id_, index);
  r.info = store_.calibration_records(id_, index);
  r.recording = [this, index](std::size_t record) {
    check_space(index, true);
    return recording(index, record);
  };
  r.commit = [this, index](std::size_t record, const std::vector<CalibrationPoint>& points,
                           const CalibrationRecordInfo& info) {
    store_.add_calibration_points(id_, index, record, points, info);
    ++units_done_;
    event("calibration", step_name(campaign_.steps[index]) + " record " +
                             std::to_string(record + 1) + " committed");
    report_progress(true);
  };
  return r;
}

void CampaignRunner::store_trial(std::size_t index, TrialRecord trial) {
  trial.campaign_id = id_;
  // The sets each alignment was compensated with: the IMU's latest, which coefficients() gave.
  const std::string& serial = bench_.config().imu.serial;
  const auto temperature = store_.latest_coefficients(serial, CoefficientKind::temperature);
  const auto slope = store_.latest_coefficients(serial, CoefficientKind::slope);
  const auto accel = store_.latest_coefficients(serial, CoefficientKind::accelerometer_triad);
  const auto gyro = store_.latest_coefficients(serial, CoefficientKind::gyro_triad);
  for (AlignmentRecord& a : trial.alignments) {
    if (a.compensation == CompensationSet::none) continue;
    if (temperature) a.temperature_set_id = temperature->id;
    if (a.compensation == CompensationSet::temperature_slope && slope) a.slope_set_id = slope->id;
    if (accel && accel_triad_applies(temperature, *accel)) a.accel_triad_set_id = accel->id;
    if (gyro) a.gyro_triad_set_id = gyro->id;
  }
  trial.step_index = index;
  store_.add_trial(trial);
  ++units_done_;
  report_progress(true);
}

void CampaignRunner::event(const std::string& kind, const std::string& message) {
  flush_log();
  store_.add_event(id_, bench_.now_s(), kind, message);
  if (observer_) observer_(kind, message);
}

void CampaignRunner::flush_log() {
  store_.add_monitor(id_, log_);
  log_.clear();
}

std::vector<Outcome> CampaignRunner::verdicts(std::size_t index) const {
  // The series' verdicts against the accuracy of now, stored with the step: a report shows
  // them as they were judged (docs/report-format.md).
  const Step& step = campaign_.steps[index];
  const std::vector<CompensationSet>* sets = nullptr;
  if (const auto* series = std::get_if<SeriesStep>(&step)) sets = &series->compensation;
  if (const auto* align = std::get_if<AlignStep>(&step)) sets = &align->compensation;
  std::vector<Outcome> out;
  if (sets == nullptr) return out;
  const std::vector<TrialRecord> trials = store_.trials(id_, index);
  for (const CompensationSet set : *sets)
    out.push_back(series_verdict(trials, set, bench_.config().imu.heading_accuracy_deg));
  return out;
}

alignment::ImuCompensation CampaignRunner::coefficients() const {
  return latest_compensation(store_, bench_.config().imu.serial);
}

fs::path recording_file(const fs::path& dir, std::int64_t campaign_id, const std::string& step_name,
                        std::size_t unit, std::size_t attempt) {
  char name[64];
  std::snprintf(name, sizeof name, "-%03zu-a%zu.log", unit + 1, attempt);
  return dir / "recordings" / ("c" + std::to_string(campaign_id) + "-" + step_name + name);
}

fs::path last_recording(const fs::path& dir, std::int64_t campaign_id, const std::string& step_name,
                        std::size_t unit) {
  fs::path last;
  std::error_code ec;
  for (std::size_t attempt = 1;; ++attempt) {
    const fs::path file = recording_file(dir, campaign_id, step_name, unit, attempt);
    if (fs::exists(file, ec)) {
      last = file;
    } else if (!fs::exists(interrupted_name(file), ec)) {
      return last;
    }
  }
}

fs::path CampaignRunner::recording_name(std::size_t step, std::size_t unit,
                                        std::size_t attempt) const {
  return recording_file(dir_, id_, step_name(campaign_.steps[step]), unit, attempt);
}

fs::path CampaignRunner::recording(std::size_t step, std::size_t unit) const {
  fs::create_directories(dir_ / "recordings");
  // A new file per attempt: the log of an interrupted or repeated attempt stays as it was.
  for (std::size_t attempt = 1;; ++attempt) {
    fs::path file = recording_name(step, unit, attempt);
    if (!fs::exists(file) && !fs::exists(interrupted_name(file))) return file;
  }
}

void CampaignRunner::report_progress(bool force) {
  if (!progress_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_progress_ < progress_period) return;
  last_progress_ = now;
  Progress p;
  p.campaign_id = id_;
  p.step_index = step_;
  p.step_count = campaign_.steps.size();
  if (step_ < campaign_.steps.size()) {
    p.step_name = step_name(campaign_.steps[step_]);
    p.step_kind = step_kind(campaign_.steps[step_]);
  }
  p.units_done = units_done_;
  p.units_total = plan_.units;
  p.state = state_;
  p.suspension = suspension_;
  p.suspensions = suspensions_;
  p.bench_s = bench_.now_s() - bench_start_s_;
  p.wall_s = std::chrono::duration<double>(now - wall_start_).count();
  // What is left: the plan's estimate of the steps not reached, and the unfinished share of
  // the current one.
  const std::vector<StepRecord> stored = store_.steps(id_);
  if (step_ < stored.size()) {
    p.step_units_done = stored[step_].done_trials;
    p.step_units_total = stored[step_].total_trials;
  }
  for (std::size_t i = step_; i < plan_.steps.size(); ++i) {
    const PlannedStep& s = plan_.steps[i];
    const double left = s.units == 0 ? 1.0
                                     : 1.0 - static_cast<double>(stored[i].done_trials) /
                                                 static_cast<double>(s.units);
    if (!stored[i].done) p.remaining_bench_s += s.estimated_s * left;
  }
  p.eta_wall_s = p.bench_s > 0.0 && p.wall_s > 0.0 ? p.remaining_bench_s * p.wall_s / p.bench_s
                                                   : std::numeric_limits<double>::quiet_NaN();
  progress_(p);
}

}  // namespace procedures
