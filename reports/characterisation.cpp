#include "reports/characterisation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string_view>

#include "alignment/units.hpp"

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

/// Consecutive means of a rate over blocks of `block` samples.
class BlockMeans {
 public:
  BlockMeans(std::size_t block, double interval_s) : block_(block), interval_s_(interval_s) {}
  /// Adds one increment, stamped at the end of its interval.
  void add(const Eigen::Vector3d& increment, double t_s) {
    if (count_ == 0) start_s_ = t_s - interval_s_;
    sum_ += increment;
    if (++count_ < block_) return;
    means_.push_back(sum_ / (static_cast<double>(block_) * interval_s_));
    centres_.push_back(0.5 * (start_s_ + t_s));
    sum_.setZero();
    count_ = 0;
  }
  const std::vector<Eigen::Vector3d>& means() const { return means_; }
  const std::vector<double>& centres() const { return centres_; }

  /// The sample standard deviation (n - 1) of the means per axis; zero with fewer than two.
  Eigen::Vector3d sigma() const {
    if (means_.size() < 2) return Eigen::Vector3d::Zero();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& m : means_)
      mean += m;
    mean /= static_cast<double>(means_.size());
    Eigen::Vector3d squares = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& m : means_)
      squares += (m - mean).cwiseAbs2();
    return (squares / static_cast<double>(means_.size() - 1)).cwiseSqrt();
  }

 private:
  std::size_t block_;
  double interval_s_;
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  std::size_t count_ = 0;
  double start_s_ = 0.0;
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

StaticRecordFigures static_record_figures(std::span<const alignment::ImuSample> samples,
                                          double rate_hz, const StaticRecordOptions& options) {
  StaticRecordFigures f;
  if (!std::isfinite(rate_hz) || !(rate_hz > 0.0)) {
    f.warnings.push_back(format("the sample rate %g Hz is not a rate: no figures", rate_hz));
    return f;
  }
  const double interval = 1.0 / rate_hz;
  alignment::AllanAccumulator gyro(interval);
  alignment::AllanAccumulator accel(interval);
  const bool averaging = std::isfinite(options.averaging_s) && options.averaging_s > 0.0;
  const auto in_run_block =
      static_cast<std::size_t>(std::llround(averaging ? options.averaging_s * rate_hz : 0.0));
  BlockMeans gyro_means(std::max<std::size_t>(1, in_run_block), interval);
  BlockMeans accel_means(std::max<std::size_t>(1, in_run_block), interval);
  const auto warmup_block = static_cast<std::size_t>(std::llround(warmup_mean_s * rate_hz));
  BlockMeans warmup_means(std::max<std::size_t>(1, warmup_block), interval);

  // The mean output, summed about the first sample so that hours of g dt keep their digits.
  Eigen::Vector3d first_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d first_dv = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero();
  std::size_t irregular = 0;
  long long lost = 0;
  double first_irregular_s = 0.0;
  std::optional<double> last_t;
  for (const alignment::ImuSample& s : samples) {
    if (!s.dtheta.allFinite() || !s.dv.allFinite() || !std::isfinite(s.t_s)) {
      ++f.rejected;
      continue;
    }
    if (last_t) {
      const double steps = (s.t_s - *last_t) * rate_hz;
      if (std::abs(steps - 1.0) > step_tolerance) {
        if (irregular++ == 0) first_irregular_s = s.t_s;
        lost += std::llround(steps) - 1;
      }
    }
    last_t = s.t_s;
    if (f.samples++ == 0) {
      first_dtheta = s.dtheta;
      first_dv = s.dv;
    }
    sum_dtheta += s.dtheta - first_dtheta;
    sum_dv += s.dv - first_dv;
    gyro.add(s.dtheta);
    accel.add(s.dv);
    if (in_run_block > 0) {
      gyro_means.add(s.dtheta, s.t_s);
      accel_means.add(s.dv, s.t_s);
    }
    if (options.warmup_band_mps2) warmup_means.add(s.dv, s.t_s);
  }
  f.hours = static_cast<double>(f.samples) * interval / alignment::hour;

  if (f.rejected > 0) {
    f.warnings.push_back(
        format("%zu samples with a NaN or an infinity left out: the record has holes there and the "
               "figures treat it as contiguous",
               f.rejected));
  }
  if (irregular > 0) {
    f.warnings.push_back(format(
        "%zu irregular sample steps (the first at t = %.3f s), %lld samples lost (negative: "
        "repeated): the time stamps do not step by 1/%g s and the figures treat the record as "
        "contiguous",
        irregular, first_irregular_s, lost, rate_hz));
  }
  if (f.samples == 0) {
    f.warnings.emplace_back("no usable samples: no figures");
    return f;
  }

  const double n = static_cast<double>(f.samples);
  f.gyro_bias = (sum_dtheta / n + first_dtheta) / interval - options.rate_b;
  f.accel_bias = (sum_dv / n + first_dv) / interval - options.specific_force_b;

  f.gyro_adev = alignment::allan_deviation(gyro);
  f.accel_adev = alignment::allan_deviation(accel);
  f.gyro_terms = alignment::noise_terms(f.gyro_adev);
  f.accel_terms = alignment::noise_terms(f.accel_adev);
  warn_terms(f.gyro_terms, "gyro", "angle random walk", "rate random walk", f.warnings);
  warn_terms(f.accel_terms, "accel", "velocity random walk", "acceleration random walk",
             f.warnings);

  for (const double tau : options.cluster_times_s) {
    const alignment::Status status = alignment::check_cluster_time(gyro, tau);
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
                 tau, gyro.base_interval_s()));
    }
  }

  if (!averaging) {
    f.warnings.push_back(
        format("averaging time %g s is not a time: no in-run bias stability", options.averaging_s));
  } else {
    f.in_run_means = gyro_means.means().size();
    f.gyro_in_run_sigma = gyro_means.sigma();
    f.accel_in_run_sigma = accel_means.sigma();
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
        warmup_means.centres(), warmup_means.means(), *options.warmup_band_mps2, final_window);
    if (w.status != alignment::Status::ok) {
      f.warnings.push_back("no warm-up time: " + std::string(alignment::describe(w.status)) +
                           format(" (%zu means of %g s, band %g micro-g)",
                                  warmup_means.means().size(), warmup_mean_s,
                                  *options.warmup_band_mps2 / (1e-6 * alignment::g0)));
    } else if (!w.settled) {
      f.warnings.push_back(format(
          "warm-up not settled: the accelerometer bias was still outside +-%g micro-g of its "
          "final level in the last quarter of the record; %.0f s is only a lower bound",
          *options.warmup_band_mps2 / (1e-6 * alignment::g0), w.time_s));
    }
    f.warmup = w;
  }
  return f;
}

}  // namespace reports
