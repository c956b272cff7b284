#include "procedures/trial.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "alignment/fine_alignment.hpp"
#include "alignment/units.hpp"
#include "devices/decode_counts.hpp"

namespace procedures {
namespace {

// Heading and roll wrap at 180 deg: an error is the short way round.
double angle_error_deg(double estimate_rad, double truth_rad) {
  return alignment::degrees(alignment::wrap_pi(estimate_rad - truth_rad));
}

std::string missing_coefficients(CompensationSet set,
                                 const alignment::ImuCompensation& coefficients) {
  if (set == CompensationSet::none) return {};
  if (!coefficients.temperature) return "no temperature (eq. 15) coefficients for this IMU";
  if (set == CompensationSet::temperature_slope && !coefficients.slope) {
    return "no slope (eq. 16) coefficients for this IMU (a set fitted against the rise above the "
           "chamber air, before schema version 9, is not applied: run calibrate-slope again)";
  }
  return {};
}

// Why eq. 16 was not applied, with the figures that decided it.
std::string slope_refusal(const alignment::WarmupCompensation& set, const TrialRecord& trial,
                          alignment::SlopeUse use) {
  char text[192];
  const alignment::WarmupArgument a = warmup_argument(trial, set);
  if (use == alignment::SlopeUse::ambient_outside) {
    std::snprintf(text, sizeof text, " (%.2f C; fitted over %.2f to %.2f C, tolerance %.1f C)",
                  a.ambient_c, set.ambient_min_c, set.ambient_max_c,
                  alignment::ambient_tolerance_c);
  } else {
    std::snprintf(text, sizeof text, " (warm-up left at power-on %.3f to %.3f)", a.at_power_on.lo,
                  a.at_power_on.hi);
  }
  return alignment::describe(use) + std::string(text);
}

}  // namespace

alignment::ImuCompensation coefficients_of(CompensationSet set,
                                           const alignment::ImuCompensation& all) {
  alignment::ImuCompensation c;
  if (set == CompensationSet::none) return c;
  c.accel_triad = all.accel_triad;
  c.gyro_triad = all.gyro_triad;
  c.temperature = all.temperature;
  if (set == CompensationSet::temperature_slope) c.slope = all.slope;
  return c;
}

alignment::WarmupArgument warmup_argument(const TrialRecord& trial,
                                          const alignment::WarmupCompensation& set) {
  alignment::WarmupArgument a;
  a.at_power_on = alignment::warmup_left(trial.power_history, set.thermal);
  a.ambient_c = std::isfinite(trial.power_on_temp_c) ? trial.power_on_temp_c : trial.start_temp_c;
  return a;
}

bool slope_inside_after(const TrialRecord& trial, const alignment::ImuCompensation& coefficients,
                        bool was_inside) {
  if (!coefficients.slope || trial.outcome == Outcome::error || trial.outcome == Outcome::aborted) {
    return was_inside;
  }
  return alignment::ambient_inside(
      *coefficients.slope, warmup_argument(trial, *coefficients.slope).ambient_c, was_inside);
}

bool slope_was_inside(std::span<const TrialRecord> earlier,
                      const alignment::ImuCompensation& coefficients) {
  bool inside = true;
  for (const TrialRecord& t : earlier)
    inside = slope_inside_after(t, coefficients, inside);
  return inside;
}

std::size_t window_samples(double duration_s, double rate_hz) {
  return static_cast<std::size_t>(std::llround(duration_s * rate_hz)) + 1;
}

std::vector<AlignmentRecord> align_window(std::span<const alignment::ImuSample> samples,
                                          const alignment::Site& site,
                                          const AlignSettings& settings,
                                          std::span<const CompensationSet> sets,
                                          const alignment::ImuCompensation& coefficients,
                                          const TrialRecord& trial, bool was_inside) {
  const alignment::Euler truth{trial.truth_heading_deg * alignment::deg,
                               trial.truth_pitch_deg * alignment::deg,
                               trial.truth_roll_deg * alignment::deg};
  alignment::FineAlignmentConfig config;
  config.window_s = settings.duration_s;
  config.coarse_s = settings.coarse_s;
  std::vector<AlignmentRecord> records;
  for (const CompensationSet set : sets) {
    AlignmentRecord r;
    r.compensation = set;
    if (std::string missing = missing_coefficients(set, coefficients); !missing.empty()) {
      r.outcome = Outcome::error;
      r.message = std::move(missing);
      records.push_back(r);
      continue;
    }
    std::vector<alignment::ImuSample> data(samples.begin(), samples.end());
    const alignment::ImuCompensation c = coefficients_of(set, coefficients);
    std::optional<alignment::WarmupArgument> argument;
    if (c.slope && !data.empty()) {
      argument = warmup_argument(trial, *c.slope);
      r.slope_use = alignment::slope_use(*c.slope, *argument, data.front().t_s, settings.duration_s,
                                         was_inside);
      r.note = alignment::describe(r.slope_use);
      if (r.slope_use != alignment::SlopeUse::applied) argument.reset();
    }
    alignment::compensate(data, c, argument);
    const alignment::AlignmentResult a = alignment::align(data, site, config);
    if (a.status != alignment::Status::ok) {
      r.outcome = Outcome::error;
      r.message = "alignment refused the data: " + std::string(alignment::describe(a.status));
      records.push_back(r);
      continue;
    }
    r.heading_deg = alignment::degrees(alignment::wrap_two_pi(a.attitude.heading));
    r.pitch_deg = alignment::degrees(a.attitude.pitch);
    r.roll_deg = alignment::degrees(a.attitude.roll);
    r.heading_sigma_deg = alignment::degrees(a.sigma.heading);
    r.pitch_sigma_deg = alignment::degrees(a.sigma.pitch);
    r.roll_sigma_deg = alignment::degrees(a.sigma.roll);
    r.heading_error_deg = angle_error_deg(a.attitude.heading, truth.heading);
    r.pitch_error_deg = angle_error_deg(a.attitude.pitch, truth.pitch);
    r.roll_error_deg = angle_error_deg(a.attitude.roll, truth.roll);
    r.slope_indicator_deg = alignment::degrees(a.slope_indicator);
    r.slope_indicator_sigma_deg = alignment::degrees(a.slope_indicator_sigma);
    // Aligned without the eq. 16 it was asked for: kept, but no compensated result.
    if (c.slope && r.slope_use != alignment::SlopeUse::applied) {
      r.outcome = Outcome::error;
      r.message = slope_refusal(*c.slope, trial, r.slope_use);
    }
    records.push_back(r);
  }
  return records;
}

alignment::Euler attitude_of(const devices::TurntableState& table) {
  const alignment::Euler axes{table.axes[0].angle_rad, table.axes[1].angle_rad,
                              table.axes[2].angle_rad};
  return alignment::euler_from_dcm(alignment::dcm_from_euler(axes));
}

TrialRecord record_and_align(Bench& bench, const AlignSettings& settings,
                             std::span<const CompensationSet> sets, const Position& position,
                             const std::filesystem::path& recording,
                             const alignment::ImuCompensation& coefficients, bool power_on,
                             bool was_inside) {
  TrialRecord t;
  t.position_deg[0] = alignment::degrees(position.outer_rad);
  t.position_deg[1] = alignment::degrees(position.middle_rad);
  t.position_deg[2] = alignment::degrees(position.inner_rad);
  t.chamber_temp_c = bench.chamber_air_c();
  t.bench_start_s = bench.now_s();

  const std::size_t needed = window_samples(settings.duration_s, bench.config().imu.rate_hz);
  std::vector<alignment::ImuSample> window;
  window.reserve(needed + 256);
  const devices::ImuStreamStats before = bench.imu().stats();
  Recording rec(bench, recording, [&window, needed](std::span<const alignment::ImuSample> samples) {
    const std::size_t room = needed - std::min(needed, window.size());
    window.insert(window.end(), samples.begin(),
                  samples.begin() + static_cast<std::ptrdiff_t>(std::min(room, samples.size())));
  });
  if (power_on) bench.set_imu_power(true);
  bench.collect(needed);
  rec.finish();
  const devices::ImuStreamStats after = bench.imu().stats();

  t.samples = window.size();
  t.lost_samples = after.decode.lost_samples - before.decode.lost_samples +
                   (after.queue_overflows - before.queue_overflows);
  t.crc_errors = after.decode.crc_errors - before.decode.crc_errors;
  t.malformed_frames = after.decode.malformed_frames - before.decode.malformed_frames;
  t.recording = recording.filename().string();
  t.start_temp_c = window.front().temp_c;
  t.power_on_temp_c = bench.power_on_temp_c();
  t.power_history = bench.power_history();
  t.end_temp_c = window.back().temp_c;

  const alignment::Euler truth = attitude_of(bench.turntable_state());
  t.truth_heading_deg = alignment::degrees(alignment::wrap_two_pi(truth.heading));
  t.truth_pitch_deg = alignment::degrees(truth.pitch);
  t.truth_roll_deg = alignment::degrees(truth.roll);

  // The window's samples against those lost on the bus or in the source's queue.
  if (devices::loss_fraction(t.samples, t.lost_samples) > bench.config().imu.max_loss_fraction ||
      t.crc_errors > 0) {
    t.outcome = Outcome::error;
    t.message = "the window lost " + std::to_string(t.lost_samples) + " samples and had " +
                std::to_string(t.crc_errors) + " CRC errors (limit: loss fraction " +
                std::to_string(bench.config().imu.max_loss_fraction) + ")";
    return t;
  }
  t.alignments = align_window(window, bench.site(), settings, sets, coefficients, t, was_inside);
  return t;
}

TrialRecord run_series_trial(Bench& bench, const SeriesStep& series, std::size_t trial_index,
                             const std::filesystem::path& recording,
                             const alignment::ImuCompensation& coefficients, bool was_inside) {
  const Position& position = series.positions.at(trial_index / series.repeats);
  if (series.start == Start::cold) {
    // Cold: unpowered in the stable chamber until the IMU has the chamber's temperature, then
    // powered and aligned at once.
    bench.set_imu_power(false);
    bench.set_chamber(series.ambient_c, true);
    bench.move_to(position);
    bench.rest_turntable();
    bench.hold(series.cold_soak_s);
    bench.move_to(position);
  } else if (series.start == Start::warm) {
    // Warm: a restart of an IMU that has been running, so every trial has its own turn-on
    // errors, then the preheat that lets its warm-up transient die away.
    bench.set_chamber(series.ambient_c, true);
    bench.move_to(position);
    bench.set_imu_power(false);
    bench.hold(series.restart_off_s);
    bench.set_imu_power(true);
    bench.hold(series.preheat_s);
  } else {
    // Restart: warmed for the preheat, switched off for off_s, then powered and aligned at once
    // (what an operator does who cycles the power of a running IMU).
    bench.set_chamber(series.ambient_c, true);
    bench.move_to(position);
    bench.set_imu_power(true);
    bench.hold(series.preheat_s);
    bench.set_imu_power(false);
    bench.hold(series.off_s);
    bench.move_to(position);
  }
  TrialRecord t = record_and_align(bench, series.align, series.compensation, position, recording,
                                   coefficients, series.start != Start::warm, was_inside);
  t.step_name = series.name;
  t.start = series.start;
  t.trial_index = trial_index;
  return t;
}

}  // namespace procedures
