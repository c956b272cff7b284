#include "procedures/runner.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>

#include "devices/input_error.hpp"
#include "procedures/trial.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;

// A trial whose data failed (losses, CRC errors) is repeated this many times in all before its
// ERROR is stored: a glitch is repeated away, a broken link does not loop for ever.
constexpr std::size_t max_attempts = 3;

// The progress display is refreshed at most this often (real time).
constexpr auto progress_period = std::chrono::milliseconds(500);

}  // namespace

CampaignRunner::CampaignRunner(Bench& bench, Store& store, Campaign campaign, std::string text,
                               fs::path dir, ProgressFn progress)
    : bench_(bench),
      store_(store),
      campaign_(std::move(campaign)),
      text_(std::move(text)),
      dir_(std::move(dir)),
      progress_(std::move(progress)) {}

std::int64_t CampaignRunner::open_campaign() {
  const std::string& serial = bench_.config().imu.serial;
  const std::optional<CampaignRecord> unfinished = store_.unfinished(text_, bench_.config().file);
  if (unfinished) {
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
      throw devices::InputError(campaign_.file.string(), "",
                                "its unfinished run (campaign " + std::to_string(unfinished->id) +
                                    ") has other steps; it cannot be resumed");
    }
    id_ = unfinished->id;
    for (const StepRecord& r : stored)
      units_done_ += r.done_trials;
    event("campaign", "resumed: " + std::to_string(units_done_) + " trials and records were done");
    return id_;
  }

  if (campaign_.coefficients_file) {
    std::size_t imported = 0;
    for (CoefficientSet set : import_coefficients(*campaign_.coefficients_file)) {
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
  std::vector<StepRecord> steps;
  for (std::size_t i = 0; i < campaign_.steps.size(); ++i) {
    StepRecord s;
    s.index = i;
    s.name = step_name(campaign_.steps[i]);
    s.kind = step_kind(campaign_.steps[i]);
    s.total_trials = units_of(campaign_.steps[i]);
    steps.push_back(s);
  }
  id_ = store_.create_campaign(record, steps);
  event("campaign", "started on " + bench_.config().file + " with IMU " + serial);
  return id_;
}

std::int64_t CampaignRunner::run() {
  wall_start_ = std::chrono::steady_clock::now();
  bench_start_s_ = bench_.now_s();
  open_campaign();
  plan_ = make_plan(campaign_, bench_.config());
  bench_.set_monitor([this] {
    if (stop_) throw Interrupted();
    report_progress(false);
  });
  bench_.set_log([this](const MonitorRecord& record) {
    log_.push_back(record);
    log_.back().step_index = step_;
    if (log_.size() >= log_batch) flush_log();
  });
  try {
    bench_.start();
    const std::vector<StepRecord> stored = store_.steps(id_);
    for (step_ = 0; step_ < campaign_.steps.size(); ++step_) {
      if (stored[step_].done) continue;
      report_progress(true);
      event("step", "started " + step_name(campaign_.steps[step_]));
      run_step(step_);
      store_.finish_step(id_, step_);
      event("step", "finished " + step_name(campaign_.steps[step_]));
    }
  } catch (const Interrupted& e) {
    detach();
    bench_.safe_stop();
    event("campaign", e.what());
    throw;
  } catch (const std::exception& e) {
    detach();
    bench_.safe_stop();
    event("fault", e.what());
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
    store_.finish_campaign(id_, CampaignState::error, e.what(), bench_.now_s() - bench_start_s_,
                           wall);
    throw;
  }
  detach();
  bench_.safe_stop();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  step_ = campaign_.steps.size();
  report_progress(true);
  event("campaign", "complete");
  store_.finish_campaign(id_, CampaignState::complete, "", bench_.now_s() - bench_start_s_, wall);
  return id_;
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
    CoefficientSet set = calibrate_temperature(bench_, *t, records);
    set.campaign_id = id_;
    store_.add_coefficients(set);
    event("calibration", "eq. 15 coefficients stored for IMU " + set.imu_serial);
  } else if (const auto* s = std::get_if<SlopeCalibrationStep>(&step)) {
    CalibrationRecords records = calibration_records(index);
    CoefficientSet set = calibrate_slope(bench_, *s, coefficients(), records);
    set.campaign_id = id_;
    store_.add_coefficients(set);
    event("calibration", "eq. 16 coefficients stored for IMU " + set.imu_serial);
  }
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
  std::set<std::size_t> done;
  for (const TrialRecord& t : store_.trials(id_, index))
    done.insert(t.trial_index);
  const std::size_t n = series.positions.size() * series.repeats;
  for (std::size_t trial = 0; trial < n; ++trial) {
    if (done.count(trial) != 0) continue;
    for (std::size_t attempt = 1;; ++attempt) {
      TrialRecord t =
          run_series_trial(bench_, series, trial, recording(index, trial), coefficients());
      if (t.outcome == Outcome::error && attempt < max_attempts) {
        event("trial",
              series.name + " trial " + std::to_string(trial + 1) + " repeated: " + t.message);
        continue;
      }
      store_trial(index, std::move(t));
      break;
    }
  }
}

CalibrationRecords CampaignRunner::calibration_records(std::size_t index) {
  CalibrationRecords r;
  r.committed = store_.steps(id_).at(index).done_trials;
  r.done = store_.calibration_points(id_, index);
  r.recording = [this, index](std::size_t record) { return recording(index, record); };
  r.commit = [this, index](std::size_t record, const std::vector<CalibrationPoint>& points) {
    store_.add_calibration_points(id_, index, record, points);
    ++units_done_;
    event("calibration", step_name(campaign_.steps[index]) + " record " +
                             std::to_string(record + 1) + " committed");
    report_progress(true);
  };
  return r;
}

void CampaignRunner::store_trial(std::size_t index, TrialRecord trial) {
  trial.campaign_id = id_;
  trial.step_index = index;
  store_.add_trial(trial);
  ++units_done_;
  report_progress(true);
}

void CampaignRunner::event(const std::string& kind, const std::string& message) {
  flush_log();
  store_.add_event(id_, bench_.now_s(), kind, message);
}

void CampaignRunner::flush_log() {
  store_.add_monitor(id_, log_);
  log_.clear();
}

void CampaignRunner::detach() {
  bench_.set_monitor({});
  bench_.set_log({});
  flush_log();
}

alignment::AccelCompensation CampaignRunner::coefficients() const {
  return latest_compensation(store_, bench_.config().imu.serial);
}

fs::path CampaignRunner::recording(std::size_t step, std::size_t unit) const {
  const fs::path dir = dir_ / "recordings";
  fs::create_directories(dir);
  // A new file per attempt: the log of an interrupted or repeated attempt stays as it was.
  for (std::size_t attempt = 1;; ++attempt) {
    char name[64];
    std::snprintf(name, sizeof name, "-%03zu-a%zu.log", unit + 1, attempt);
    fs::path file =
        dir / ("c" + std::to_string(id_) + "-" + step_name(campaign_.steps[step]) + name);
    if (!fs::exists(file)) return file;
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
  p.bench_s = bench_.now_s() - bench_start_s_;
  p.wall_s = std::chrono::duration<double>(now - wall_start_).count();
  // What is left: the plan's estimate of the steps not reached, and the unfinished share of
  // the current one.
  const std::vector<StepRecord> stored = store_.steps(id_);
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
