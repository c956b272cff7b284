#include "reports/characterisation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string_view>
#include <variant>

#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "alignment/units.hpp"
#include "devices/can/imu_log.hpp"
#include "procedures/runner.hpp"

namespace reports {
namespace {

/// The averaging time of the warm-up's means [s], as IEEE Std 952's warm-up plots use.
constexpr double warmup_mean_s = 10.0;
/// A t_s step further than this fraction of an interval from 1 / rate is a lost or repeated
/// sample (the IMU's counter has no jitter; a CSV's decimals round far below this).
constexpr double step_tolerance = 0.25;

// printf into a string, its arguments checked against the literal pattern like printf's.
__attribute__((format(printf, 1, 2))) std::string format(const char* pattern, ...) {
  char text[320];
  std::va_list args;
  va_start(args, pattern);
  std::vsnprintf(text, sizeof text, pattern, args);
  va_end(args);
  return text;
}

/// Consecutive means of a rate over blocks of `block` samples: their count and spread from
/// running sums (Welford's update), and, when `keep`, the means themselves and their times.
class BlockMeans {
 public:
  BlockMeans(std::size_t block, double interval_s, bool keep)
      : block_(block), interval_s_(interval_s), keep_(keep) {}
  /// Adds one increment, stamped at the end of its interval.
  void add(const Eigen::Vector3d& increment, double t_s) {
    if (count_ == 0) start_s_ = t_s - interval_s_;
    sum_ += increment;
    if (++count_ < block_) return;
    const Eigen::Vector3d m = sum_ / (static_cast<double>(block_) * interval_s_);
    ++means_count_;
    const Eigen::Vector3d delta = m - mean_;
    mean_ += delta / static_cast<double>(means_count_);
    squares_ += delta.cwiseProduct(m - mean_);
    if (keep_) {
      means_.push_back(m);
      centres_.push_back(0.5 * (start_s_ + t_s));
    }
    sum_.setZero();
    count_ = 0;
  }
  std::size_t count() const { return means_count_; }
  const std::vector<Eigen::Vector3d>& means() const { return means_; }
  const std::vector<double>& centres() const { return centres_; }

  /// The sample standard deviation (n - 1) of the means per axis; zero with fewer than two.
  Eigen::Vector3d sigma() const {
    if (means_count_ < 2) return Eigen::Vector3d::Zero();
    return (squares_ / static_cast<double>(means_count_ - 1)).cwiseSqrt();
  }

 private:
  std::size_t block_;
  double interval_s_;
  bool keep_;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  std::size_t count_ = 0;
  double start_s_ = 0.0;
  std::size_t means_count_ = 0;
  Eigen::Vector3d mean_ = Eigen::Vector3d::Zero();     // of the means so far
  Eigen::Vector3d squares_ = Eigen::Vector3d::Zero();  // sum of squared deviations from it
  std::vector<Eigen::Vector3d> means_;
  std::vector<double> centres_;
};

/// A rate random walk read from points no better than this (fewer than ~50 clusters) is flagged.
constexpr double few_clusters_error = 0.10;

/// One warning per noise term of each axis that was not found, with its note.
void warn_terms(const std::array<alignment::NoiseTerms, 3>& terms, std::string_view sensor,
                const char* random_walk, const char* rate_random_walk,
                std::vector<std::string>& warnings) {
  static constexpr const char* axes[3] = {"x", "y", "z"};
  for (std::size_t a = 0; a < 3; ++a) {
    const auto warn = [&](const alignment::NoiseTerm& t, const char* name) {
      if (!t.found) {
        warnings.push_back(std::string(sensor) + " " + axes[a] + ": " + name +
                           " not found: " + t.note);
      }
    };
    warn(terms[a].random_walk, random_walk);
    warn(terms[a].bias_instability, "bias instability");
    warn(terms[a].rate_random_walk, rate_random_walk);
    // The rising side of a Gauss-Markov drift's hump has the same +1/2 slope over an octave or
    // two: read only from the few-cluster end of a record, the term may be that and not a walk.
    const alignment::NoiseTerm& rrw = terms[a].rate_random_walk;
    if (rrw.found && rrw.relative_error > few_clusters_error) {
      warnings.push_back(format(
          "%s %s: %s read only from cluster times with few clusters (+-%.0f %%): a correlated "
          "drift rises the same way; confirm it on a longer record",
          std::string(sensor).c_str(), axes[a], rate_random_walk, 100.0 * rrw.relative_error));
    }
  }
}

}  // namespace

/// What a StaticRecordAccumulator keeps between samples.
struct StaticRecordAccumulator::State {
  State(double rate, const StaticRecordOptions& o)
      : rate_hz(rate),
        options(o),
        valid(std::isfinite(rate) && rate > 0.0),
        interval(valid ? 1.0 / rate : 0.0),
        averaging(std::isfinite(o.averaging_s) && o.averaging_s > 0.0),
        in_run_block(static_cast<std::size_t>(
            std::llround(averaging && valid ? o.averaging_s * rate : 0.0))),
        gyro(interval),
        accel(interval),
        gyro_means(std::max<std::size_t>(1, in_run_block), interval, false),
        accel_means(std::max<std::size_t>(1, in_run_block), interval, false),
        warmup_means(
            std::max<std::size_t>(
                1, static_cast<std::size_t>(std::llround(valid ? warmup_mean_s * rate : 0.0))),
            interval, true) {}

  double rate_hz;
  StaticRecordOptions options;
  bool valid;
  double interval;
  bool averaging;
  std::size_t in_run_block;
  alignment::AllanAccumulator gyro;
  alignment::AllanAccumulator accel;
  BlockMeans gyro_means;
  BlockMeans accel_means;
  BlockMeans warmup_means;
  std::size_t samples = 0;
  std::size_t rejected = 0;
  // The mean output, summed about the first sample so that hours of g dt keep their digits.
  Eigen::Vector3d first_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d first_dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero();
  std::size_t irregular = 0;
  long long lost = 0;
  double first_irregular_s = 0.0;
  std::optional<double> last_t;
};

StaticRecordAccumulator::StaticRecordAccumulator(double rate_hz, const StaticRecordOptions& options)
    : state_(std::make_unique<State>(rate_hz, options)) {}

StaticRecordAccumulator::~StaticRecordAccumulator() = default;

void StaticRecordAccumulator::add(const alignment::ImuSample& s) {
  State& a = *state_;
  if (!a.valid) return;
  if (!s.dtheta.allFinite() || !s.dv.allFinite() || !std::isfinite(s.t_s)) {
    ++a.rejected;
    return;
  }
  if (a.last_t) {
    const double steps = (s.t_s - *a.last_t) * a.rate_hz;
    if (std::abs(steps - 1.0) > step_tolerance) {
      if (a.irregular++ == 0) a.first_irregular_s = s.t_s;
      a.lost += std::llround(steps) - 1;
    }
  }
  a.last_t = s.t_s;
  if (a.samples++ == 0) {
    a.first_dtheta = s.dtheta;
    a.first_dv = s.dv;
  }
  a.sum_dtheta += s.dtheta - a.first_dtheta;
  a.sum_dv += s.dv - a.first_dv;
  a.gyro.add(s.dtheta);
  a.accel.add(s.dv);
  if (a.in_run_block > 0) {
    a.gyro_means.add(s.dtheta, s.t_s);
    a.accel_means.add(s.dv, s.t_s);
  }
  if (a.options.warmup_band_mps2) a.warmup_means.add(s.dv, s.t_s);
}

StaticRecordFigures StaticRecordAccumulator::figures() const {
  const State& a = *state_;
  const StaticRecordOptions& options = a.options;
  const double rate_hz = a.rate_hz;
  StaticRecordFigures f;
  if (!a.valid) {
    f.warnings.push_back(format("the sample rate %g Hz is not a rate: no figures", rate_hz));
    return f;
  }
  const double interval = a.interval;
  f.samples = a.samples;
  f.rejected = a.rejected;
  f.hours = static_cast<double>(f.samples) * interval / alignment::hour;

  if (f.rejected > 0) {
    f.warnings.push_back(
        format("%zu samples with a NaN or an infinity left out: the record has holes there and the "
               "figures treat it as contiguous",
               f.rejected));
  }
  if (a.irregular > 0) {
    f.warnings.push_back(format(
        "%zu irregular sample steps (the first at t = %.3f s), %lld samples lost (negative: "
        "repeated): the time stamps do not step by 1/%g s and the figures treat the record as "
        "contiguous",
        a.irregular, a.first_irregular_s, a.lost, rate_hz));
  }
  if (f.samples == 0) {
    f.warnings.emplace_back("no usable samples: no figures");
    return f;
  }

  const double n = static_cast<double>(f.samples);
  f.gyro_bias = (a.sum_dtheta / n + a.first_dtheta) / interval - options.rate_b;
  f.accel_bias = (a.sum_dv / n + a.first_dv) / interval - options.specific_force_b;

  f.gyro_adev = alignment::allan_deviation(a.gyro);
  f.accel_adev = alignment::allan_deviation(a.accel);
  f.gyro_terms = alignment::noise_terms(f.gyro_adev);
  f.accel_terms = alignment::noise_terms(f.accel_adev);
  warn_terms(f.gyro_terms, "gyro", "angle random walk", "rate random walk", f.warnings);
  warn_terms(f.accel_terms, "accel", "velocity random walk", "acceleration random walk",
             f.warnings);

  for (const double tau : options.cluster_times_s) {
    const alignment::Status status = alignment::check_cluster_time(a.gyro, tau);
    if (status != alignment::Status::ok) f.unresolved_cluster_times_s.push_back(tau);
    if (status == alignment::Status::too_short) {
      f.warnings.push_back(format(
          "cluster time %g s not resolvable: the %.2f h record holds fewer than %zu clusters of "
          "it (at least %.2f h needed)",
          tau, f.hours, alignment::min_allan_clusters,
          static_cast<double>(alignment::min_allan_clusters) * tau / alignment::hour));
    } else if (status != alignment::Status::ok) {
      f.warnings.push_back(
          format("cluster time %g s not resolvable: not positive or below the sample interval "
                 "%g s",
                 tau, a.gyro.base_interval_s()));
    }
  }

  if (!a.averaging) {
    f.warnings.push_back(
        format("averaging time %g s is not a time: no in-run bias stability", options.averaging_s));
  } else {
    f.in_run_means = a.gyro_means.count();
    f.gyro_in_run_sigma = a.gyro_means.sigma();
    f.accel_in_run_sigma = a.accel_means.sigma();
    if (f.in_run_means < 2) {
      f.warnings.push_back(
          format("the %.0f s record is too short for two %g s means: no in-run bias stability",
                 n * interval, options.averaging_s));
    }
  }

  if (options.warmup_band_mps2) {
    // The final level: the mean of the record's last quarter, which must be long against the
    // warm-up's time constant for the figure to mean anything (alignment::warmup_time).
    const double final_window = 0.25 * n * interval;
    const alignment::WarmupTime w = alignment::warmup_time(
        a.warmup_means.centres(), a.warmup_means.means(), *options.warmup_band_mps2, final_window);
    if (w.status != alignment::Status::ok) {
      f.warnings.push_back("no warm-up time: " + std::string(alignment::describe(w.status)) +
                           format(" (%zu means of %g s, band %g micro-g)", a.warmup_means.count(),
                                  warmup_mean_s, *options.warmup_band_mps2 / micro_g));
    } else if (!w.settled) {
      f.warnings.push_back(format(
          "warm-up not settled: the accelerometer bias was still outside +-%g micro-g of its "
          "final level in the last quarter of the record; %.0f s is only a lower bound",
          *options.warmup_band_mps2 / micro_g, w.time_s));
    }
    f.warmup = w;
  }
  return f;
}

StaticRecordFigures static_record_figures(std::span<const alignment::ImuSample> samples,
                                          double rate_hz, const StaticRecordOptions& options) {
  StaticRecordAccumulator accumulator(rate_hz, options);
  for (const alignment::ImuSample& s : samples)
    accumulator.add(s);
  return accumulator.figures();
}

}  // namespace reports

namespace reports {
namespace {

using Json = nlohmann::ordered_json;

Json triple_json(const Eigen::Vector3d& v, double scale) {
  return {v.x() / scale, v.y() / scale, v.z() / scale};
}

Json term_json(const alignment::NoiseTerm& t, double scale) {
  Json j = {{"found", t.found}};
  if (t.found) {
    j["value"] = t.value / scale;
    j["tau_s"] = t.tau_s;
    j["relative_error"] = t.relative_error;
  } else {
    j["value"] = nullptr;
    j["note"] = t.note;
  }
  return j;
}

Json sensor_json(const SensorUnits& s, const std::vector<alignment::AllanPoint>& adev,
                 const std::array<alignment::NoiseTerms, 3>& terms,
                 const std::array<const char*, 3>& keys) {
  Json points = Json::array();
  for (const alignment::AllanPoint& p : adev) {
    points.push_back({{"tau_s", p.tau_s},
                      {"clusters", p.clusters},
                      {"relative_error", p.relative_error},
                      {"adev", triple_json(p.adev, s.adev_scale)}});
  }
  Json axes = Json::array();
  for (std::size_t a = 0; a < 3; ++a) {
    axes.push_back({{keys[0], term_json(terms[a].random_walk, s.random_walk_scale)},
                    {keys[1], term_json(terms[a].bias_instability, s.adev_scale)},
                    {keys[2], term_json(terms[a].rate_random_walk, s.rate_random_walk_scale)}});
  }
  return {{"adev_unit", s.adev_unit}, {"adev", points}, {"terms", axes}};
}

// What an IMU at rest at the table angles `deg` (outer, middle, inner) senses on `site`.
alignment::RestInput rest_at(double heading_deg, double pitch_deg, double roll_deg,
                             const alignment::Site& site) {
  return alignment::rest_input(
      alignment::dcm_from_euler(
          {heading_deg * alignment::deg, pitch_deg * alignment::deg, roll_deg * alignment::deg}),
      site);
}

}  // namespace

std::string term_text(const alignment::NoiseTerm& term, double scale) {
  if (!term.found) return "not found";
  return format("%.4g ±%.2g %% at %.4g s", term.value / scale, 100.0 * term.relative_error,
                term.tau_s);
}

nlohmann::ordered_json static_record_json(const StaticRecordFigures& f,
                                          const StaticRecordOptions& o, bool biases) {
  Json j = {
      {"samples", f.samples},
      {"hours", f.hours},
      {"rejected", f.rejected},
      {"gyro", sensor_json(gyro_units, f.gyro_adev, f.gyro_terms,
                           {"arw_deg_per_sqrt_h", "bias_instability_dph", "rrw_dph_per_sqrt_h"})},
      {"accel", sensor_json(accel_units, f.accel_adev, f.accel_terms,
                            {"vrw_ug_per_sqrt_hz", "bias_instability_ug",
                             "acceleration_random_walk_ug_per_sqrt_h"})},
      {"averaging_s", o.averaging_s},
      {"in_run_means", f.in_run_means},
      {"warnings", f.warnings}};
  j["gyro"]["bias_dph"] = biases ? triple_json(f.gyro_bias, deg_per_hour) : Json(nullptr);
  j["accel"]["bias_ug"] = biases ? triple_json(f.accel_bias, micro_g) : Json(nullptr);
  const bool in_run = f.in_run_means >= 2;
  j["gyro"]["in_run_sigma_dph"] =
      in_run ? triple_json(f.gyro_in_run_sigma, deg_per_hour) : Json(nullptr);
  j["accel"]["in_run_sigma_ug"] =
      in_run ? triple_json(f.accel_in_run_sigma, micro_g) : Json(nullptr);
  if (f.warmup && f.warmup->status == alignment::Status::ok && o.warmup_band_mps2) {
    j["warmup"] = {{"time_s", f.warmup->time_s},
                   {"settled", f.warmup->settled},
                   {"band_ug", *o.warmup_band_mps2 / micro_g},
                   {"final_level_ug", triple_json(f.warmup->final_level, micro_g)}};
  } else {
    j["warmup"] = nullptr;
  }
  return j;
}

std::vector<StaticRecordReport> static_record_reports(
    const std::vector<procedures::StepRecord>& steps, std::int64_t campaign_id,
    const std::filesystem::path& dir, const procedures::ImuSetup& imu, const alignment::Site& site,
    const procedures::Campaign* campaign, std::vector<std::string>& missing) {
  std::vector<StaticRecordReport> out;
  for (const procedures::StepRecord& step : steps) {
    if (step.kind != "static-record" || step.done_trials == 0) continue;
    StaticRecordReport r;
    r.step = step.name;
    r.start = step.start.value_or(procedures::Start::warm);
    const procedures::StaticRecordStep* given = nullptr;
    if (campaign != nullptr) {
      for (const procedures::Step& s : campaign->steps) {
        const auto* record = std::get_if<procedures::StaticRecordStep>(&s);
        if (record != nullptr && record->name == step.name) given = record;
      }
    }
    if (given != nullptr) {
      r.options.averaging_s = given->averaging_s;
      r.options.cluster_times_s = given->cluster_times_s;
      if (given->start == procedures::Start::cold)
        r.options.warmup_band_mps2 = given->warmup_band_ug * micro_g;
    } else {
      missing.push_back("the options of static record " + step.name +
                        ": not in the campaign file, its figures use the defaults");
      if (r.start == procedures::Start::cold)
        r.options.warmup_band_mps2 = procedures::StaticRecordStep{}.warmup_band_ug * micro_g;
    }
    const alignment::RestInput rest =
        rest_at(step.position_deg[0], step.position_deg[1], step.position_deg[2], site);
    r.options.specific_force_b = rest.specific_force_b;
    r.options.rate_b = rest.rate_b;
    const std::filesystem::path file = procedures::last_recording(dir, campaign_id, step.name, 0);
    if (file.empty()) {
      missing.push_back("the recording of static record " + step.name + ": no figures of it");
      continue;
    }
    r.recording = file.filename().string();
    // Streamed: a static record is hours to days of samples, never held in memory.
    StaticRecordAccumulator accumulator(imu.rate_hz, r.options);
    devices::can::read_imu_log(file, imu.framing, imu.rate_hz,
                               [&](const alignment::ImuSample& s) { accumulator.add(s); });
    r.figures = accumulator.figures();
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<RepeatabilityReport> repeatability_reports(
    const std::vector<procedures::StepRecord>& steps,
    const std::vector<procedures::TrialRecord>& trials, const std::filesystem::path& dir,
    const procedures::ImuSetup& imu, const alignment::Site& site,
    std::vector<std::string>& missing) {
  std::vector<RepeatabilityReport> out;
  for (const procedures::StepRecord& step : steps) {
    if (step.kind != "series" || step.start != procedures::Start::warm ||
        step.total_trials < min_power_ons) {
      continue;
    }
    std::vector<Eigen::Vector3d> gyro;
    std::vector<Eigen::Vector3d> accel;
    double window_s = 0.0;
    for (const procedures::TrialRecord& t : trials) {
      if (t.step_index != step.index || t.recording.empty() || t.samples < 2 ||
          t.outcome == procedures::Outcome::error || t.outcome == procedures::Outcome::aborted) {
        continue;
      }
      const std::filesystem::path file = dir / "recordings" / t.recording;
      if (!std::filesystem::exists(file)) {
        missing.push_back("the recording " + t.recording + ": left out of the repeatability");
        continue;
      }
      // The trial's window: the recording's first `samples` samples, as it was aligned.
      std::size_t n = 0;
      Eigen::Vector3d dtheta = Eigen::Vector3d::Zero();
      Eigen::Vector3d dv = Eigen::Vector3d::Zero();
      devices::can::read_imu_log(file, imu.framing, imu.rate_hz,
                                 [&](const alignment::ImuSample& s) {
                                   if (n == t.samples) return;
                                   dtheta += s.dtheta;
                                   dv += s.dv;
                                   ++n;
                                 });
      const double seconds = static_cast<double>(n) / imu.rate_hz;
      const alignment::RestInput rest =
          rest_at(t.truth_heading_deg, t.truth_pitch_deg, t.truth_roll_deg, site);
      gyro.push_back(dtheta / seconds - rest.rate_b);
      accel.push_back(dv / seconds - rest.specific_force_b);
      window_s = seconds;
    }
    if (gyro.size() < min_power_ons) continue;
    RepeatabilityReport r;
    r.series = step.name;
    r.window_s = window_s;
    r.gyro = alignment::turn_on_repeatability(gyro, repeatability_confidence);
    r.accel = alignment::turn_on_repeatability(accel, repeatability_confidence);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace reports
