// Warm and cold starts of the paper's IMU over many seeds, against the error theory. Labelled
// "slow" (about ten seconds in a release build), so the sanitizer run leaves it out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/compensation.hpp"
#include "alignment/fine_alignment.hpp"
#include "tests/alignment/simulated_recording.hpp"
#include "tests/alignment/switched_imu.hpp"

namespace {

using alignment::deg;
using alignment::Euler;
using alignment::ImuSample;
using bench_test::record_at_rest;
using devices::sim::ImuErrorModel;
using devices::sim::ImuModel;

const alignment::Site site{bench_test::paper_latitude, 300.0};
constexpr double rate_hz = 200.0;
constexpr double ambient_c = 20.0;
constexpr double preheat_s = 3600.0;
constexpr int seed_count = 120;

/// The default model with the nominal warm-up at every turn-on.
ImuErrorModel fixed_warmup() {
  ImuErrorModel m;
  m.warmup_amplitude_spread = 0.0;
  m.warmup_tau_spread = 0.0;
  return m;
}

// A start of the IMU at rest at `truth`: cold (from a soak at ambient), warm (preheated, as a
// series preheats) or a restart (preheated, then off for `off_s` and recorded from power-on).
// Warm and restart of a seed share their aligned turn-on's errors and white noise.
enum class Kind { cold, warm, restart };

std::vector<ImuSample> start(const ImuErrorModel& model, std::uint64_t seed, const Euler& truth,
                             Kind kind, double duration_s = 300.0, double rate = rate_hz,
                             double off_s = 10.0) {
  ImuModel imu(model, site, rate, seed, ambient_c);
  imu.set_power(true);
  if (kind != Kind::cold) {
    imu.advance(preheat_s, ambient_c);
    imu.set_power(false);
    imu.advance(kind == Kind::warm ? 10.0 : off_s, ambient_c);
    imu.set_power(true);
    if (kind == Kind::warm) imu.advance(preheat_s, ambient_c);
  }
  return record_at_rest(imu, truth, duration_s, ambient_c);
}

alignment::AlignmentResult aligned(const std::vector<ImuSample>& samples) {
  const auto r = alignment::align(samples, site);
  EXPECT_EQ(r.status, alignment::Status::ok);
  return r;
}

double heading_error(const std::vector<ImuSample>& samples, const Euler& truth,
                     alignment::AlignmentResult* result = nullptr) {
  const auto r = aligned(samples);
  if (result != nullptr) *result = r;
  return alignment::wrap_pi(r.attitude.heading - truth.heading);
}

/// The paper's IMU with only its warm-up and thermal behaviour, the nominal warm-up at every
/// turn-on: no drift, bias, slow drifts or noise.
ImuErrorModel ramp_only() {
  ImuErrorModel m = fixed_warmup();
  m.gyro_instability_sigma = 0.0;
  m.accel_instability_sigma = 0.0;
  m.gyro_rate_random_walk = 0.0;
  m.gyro_drift_sigma = 0.0;
  m.accel_bias_sigma = 0.0;
  m.angle_random_walk = 0.0;
  m.velocity_random_walk = 0.0;
  m.temperature_noise_c = 0.0;
  return m;
}

/// Eq. 15 and 16 fitted the way the calibrations do them: eq. 15 a cubic through the whole
/// thermal curve, eq. 16 from a slope calibration at the ambient (bench_test::
/// slope_calibration_records): cold starts recorded for `record_s` from power-on and restarts
/// after 10 s to an hour off, against the known gravity at rest, nothing from the simulator's
/// truth but the thermal curve eq. 15 stands for. The cold starts have the default model's
/// turn-on spread of the warm-up, so the fit is of the mean warm-up; 20 of them bring its error
/// to 4.6 % / sqrt(20) = 1 % of the ramp.
alignment::ImuCompensation slope_calibration(double record_s) {
  bench_test::SlopeCalibrationPlan plan;
  plan.ambients_c = {ambient_c};
  plan.cold_starts = 20;
  plan.record_s = record_s;
  alignment::ImuCompensation c = bench_test::eq15_of(ImuErrorModel{}, site);
  const auto records = bench_test::slope_calibration_records(ImuErrorModel{}, site, 10001, plan, c);
  const alignment::WarmupFit fit = alignment::fit_warmup(records);
  EXPECT_EQ(fit.status, alignment::Status::ok);
  c.slope = fit.set;
  return c;
}

/// Eq. 16's argument for a window of `model` and `seed` after `history`, at the ambient.
alignment::WarmupArgument argument_of(const alignment::ImuCompensation& c,
                                      const alignment::PowerHistory& history) {
  return {alignment::warmup_left(history, c.slope->thermal), ambient_c};
}

/// The power histories start() gives its windows: a soak of unknown length before the first
/// power-on (the IMU was made soaked), then the preheat and the off time.
alignment::PowerHistory history_of(Kind kind, double off_s = 10.0) {
  if (kind == Kind::cold) return {{-1e9}};
  return {{-1e9, preheat_s, kind == Kind::warm ? -10.0 : -off_s}};
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v)
    s += x;
  return s / static_cast<double>(v.size());
}

double sample_std(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0.0;
  for (double x : v)
    s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v)
    s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(WarmColdStatistics, ThePapersImuMeetsTheErrorTheoryOverManySeeds) {
  // Noise-free response to the cold start's nominal warm-up (and self-heating) at each heading.
  std::map<double, double> ramp_response;
  for (double h : bench_test::test_headings_deg()) {
    const Euler truth{h * deg, 0.0, 0.0};
    ramp_response[h] = heading_error(start(ramp_only(), 1, truth, Kind::cold), truth) -
                       heading_error(start(ramp_only(), 1, truth, Kind::warm), truth);
  }
  const alignment::ImuCompensation compensation = slope_calibration(1800.0);

  std::vector<double> warm_errors;
  std::vector<double> warm_indicators;
  std::vector<double> compensated_relative;
  for (int seed = 1; seed <= seed_count; ++seed) {
    const double h = bench_test::test_headings_deg()[static_cast<std::size_t>(seed) % 8];
    const Euler truth{h * deg, 0.0, 0.0};
    const auto id = static_cast<std::uint64_t>(seed);
    auto warm = start(ImuErrorModel{}, id, truth, Kind::warm);
    alignment::AlignmentResult warm_r;
    const double warm_error = heading_error(warm, truth, &warm_r);
    warm_errors.push_back(warm_error);
    warm_indicators.push_back(warm_r.slope_indicator);

    // With a fixed warm-up and without slow drifts, a seed's cold and warm starts share their
    // turn-on errors and white noise (a cold start is the seed's first turn-on, so here the
    // warm one is its first too), so cold minus warm is the response to the warm-up alone,
    // and the filter is linear in it: the cross terms (the ramp times the misalignment, ~1e-3
    // relative of 0.3 deg) stay far below 0.003 deg.
    ImuErrorModel fixed = fixed_warmup();
    fixed.gyro_instability_sigma = 0.0;
    fixed.accel_instability_sigma = 0.0;
    fixed.gyro_rate_random_walk = 0.0;
    ImuModel first(fixed, site, rate_hz, id, ambient_c);
    first.set_power(true);
    first.advance(preheat_s, ambient_c);
    const double fixed_warm = heading_error(record_at_rest(first, truth, 300.0, ambient_c), truth);
    alignment::AlignmentResult cold_r;
    auto cold_fixed = start(fixed, id, truth, Kind::cold);
    const double cold_error = heading_error(cold_fixed, truth, &cold_r);
    EXPECT_NEAR(cold_error - fixed_warm, ramp_response[h], 0.003 * deg) << "seed " << seed;

    // The slope indicator (fine minus analytic heading) is about the ramp response on a cold
    // start and about zero on a warm one, 16 of its sigmas (0.009 deg) apart: the midpoint
    // separates every run.
    const double midpoint = 0.5 * ramp_response[h];
    EXPECT_LT(std::abs(warm_r.slope_indicator), std::abs(midpoint)) << "seed " << seed;
    EXPECT_GT(cold_r.slope_indicator / midpoint, 1.0) << "seed " << seed;

    // A cold start of the default model (its warm-up's amplitude and time constant drawn per
    // turn-on) compensated by the fitted eq. 16: what is left is the turn-on's departure from
    // the mean warm-up, relative to the ramp response.
    auto cold = start(ImuErrorModel{}, id, truth, Kind::cold);
    const alignment::WarmupArgument cold_argument =
        argument_of(compensation, history_of(Kind::cold));
    EXPECT_EQ(alignment::slope_use(*compensation.slope, cold_argument, cold.front().t_s, 300.0),
              alignment::SlopeUse::applied);
    alignment::compensate(cold, compensation, cold_argument);
    // The warm start of the same turn-on (the seed's first) with the default model.
    ImuModel same(ImuErrorModel{}, site, rate_hz, id, ambient_c);
    same.set_power(true);
    same.advance(preheat_s, ambient_c);
    auto same_window = record_at_rest(same, truth, 300.0, ambient_c);
    alignment::compensate(same_window, compensation);
    const double same_warm = heading_error(same_window, truth);
    compensated_relative.push_back((heading_error(cold, truth) - same_warm) / ramp_response[h]);
  }

  // Drift (0.0045 deg/h turn-on and 0.0025 deg/h Gauss-Markov: 0.0051 deg/h east, 0.0225 deg),
  // white noise (0.017 deg) and the accelerometers' Gauss-Markov ramp (about 0.005 deg) give
  // 0.029 deg; a sample std of 120 runs is known to about 6.5 %, which makes 0.024-0.034 deg
  // 2.5 sigma.
  const double precision = sample_std(warm_errors);
  EXPECT_GT(precision, 0.024 * deg);
  EXPECT_LT(precision, 0.034 * deg);
  // The mean is zero within 3 sigma / sqrt(120) = 0.008 deg.
  EXPECT_LT(std::abs(mean(warm_errors)), 0.008 * deg);
  // The indicator's spread on warm starts is what its 1-sigma says, within the 6.5 % of the
  // estimate and the approximation of the formula (docs/alignment.md): +-25 %.
  const double indicator_sigma =
      alignment::slope_indicator_sigma(alignment::FineAlignmentConfig{}, 300.0, site);
  EXPECT_NEAR(sample_std(warm_indicators), indicator_sigma, 0.25 * indicator_sigma);

  // Compensated cold minus warm, relative to the ramp response: the warm-up's amplitude spread
  // (4 %) and its time constant's (3 %, which moves the 5-minute change by 0.73 of itself)
  // give 0.046 of the ramp; the slow drifts of one turn-on over its hour of preheat (the
  // Gauss-Markov gyro decorrelates: 0.0035 deg/h, 0.015 deg) add 0.04 of a 0.4 deg ramp:
  // 0.061. An rms of 120 is known to 6.5 %; 0.5x-1.5x of it is the tolerance, since the ramp
  // response changes with the heading by up to 2x and the relative figure with it.
  const double relative = rms(compensated_relative);
  EXPECT_GT(relative, 0.5 * 0.061);
  EXPECT_LT(relative, 1.5 * 0.061);
  EXPECT_LT(std::abs(mean(compensated_relative)), 3.0 * 0.061 / std::sqrt(120.0) + 0.02);
  RecordProperty("warm_precision_deg", std::to_string(precision / deg));
  RecordProperty("warm_mean_deg", std::to_string(mean(warm_errors) / deg));
  RecordProperty("warm_indicator_std_deg", std::to_string(sample_std(warm_indicators) / deg));
  RecordProperty("indicator_sigma_deg", std::to_string(indicator_sigma / deg));
  std::printf("warm precision %.4f deg, mean %+.4f deg, indicator std %.4f deg (sigma %.4f)\n",
              precision / deg, mean(warm_errors) / deg, sample_std(warm_indicators) / deg,
              indicator_sigma / deg);
  std::printf("compensated cold - warm: rms %.3f, mean %+.3f of the ramp response\n", relative,
              mean(compensated_relative));
  for (const auto& [h, r] : ramp_response)
    std::printf("ramp response at %.1f deg: %+.4f deg\n", h, r / deg);
}

TEST(WarmColdStatistics, Eq16BarelyMovesWarmStartsAndShortRestarts) {
  // Eq. 15 + 16 against eq. 15 alone is eq. 16 against nothing. A warm start after the hour's
  // preheat has exp(-3600 / 500) = 0.07 % of its warm-up left; a 10 s restart after it has
  // 1 - exp(-10 / 1000) = 1 % of a cold start's, whose ramp response is 0.35-0.51 deg: eq. 16
  // moves them by at most 0.0003 and 0.005 deg (the correction is right: that is what they
  // carry). Tilt: 1 % of the 3e-4 g warm-up is 3 micro-g, under 0.0002 deg.
  for (const double record_s : {1800.0, 4200.0}) {
    const alignment::ImuCompensation compensation = slope_calibration(record_s);
    alignment::ImuCompensation eq15 = compensation;
    eq15.slope.reset();
    double worst_warm = 0.0;
    double worst_restart = 0.0;
    double worst_tilt = 0.0;
    for (int seed = 1; seed <= 40; ++seed) {
      const double h = bench_test::test_headings_deg()[static_cast<std::size_t>(seed) % 8];
      const Euler truth{h * deg, 0.0, 0.0};
      for (const Kind kind : {Kind::warm, Kind::restart}) {
        auto raw = start(ImuErrorModel{}, 500 + static_cast<std::uint64_t>(seed), truth, kind);
        auto compensated = raw;
        alignment::compensate(raw, eq15);
        const alignment::WarmupArgument argument = argument_of(compensation, history_of(kind));
        ASSERT_EQ(
            alignment::slope_use(*compensation.slope, argument, compensated.front().t_s, 300.0),
            alignment::SlopeUse::applied);
        alignment::compensate(compensated, compensation, argument);
        const auto a = aligned(raw);
        const auto b = aligned(compensated);
        double& worst = kind == Kind::warm ? worst_warm : worst_restart;
        worst =
            std::max(worst, std::abs(alignment::wrap_pi(b.attitude.heading - a.attitude.heading)));
        worst_tilt = std::max({worst_tilt, std::abs(b.attitude.pitch - a.attitude.pitch),
                               std::abs(b.attitude.roll - a.attitude.roll)});
      }
    }
    std::printf(
        "records of %.0f s: eq. 16 moves warm headings by at most %.4f deg, 10 s restarts by "
        "%.4f deg, tilts by %.4f deg\n",
        record_s, worst_warm / deg, worst_restart / deg, worst_tilt / deg);
    EXPECT_LT(worst_warm, 0.001 * deg) << record_s;
    EXPECT_LT(worst_restart, 0.006 * deg) << record_s;
    EXPECT_LT(worst_tilt, 0.0005 * deg) << record_s;
  }
}

TEST(WarmColdStatistics, ARestartAfterTenSecondsIsAWarmStartAndAfterASoakACold) {
  // The same seed's warm start and restart share their turn-on errors and white noise: a 10 s
  // restart carries 1 % of a cold start's warm-up (0.005 deg of heading) and the slow drifts
  // of the preheat it skipped (0.015 deg at 1 sigma), well within 0.05 deg. A restart after
  // 4 h off is a cold start: the full ramp response, within that same 0.015 deg of drifts and
  // the 4.6 % spread of the warm-up (0.025 deg at 33.7 deg): 4 sigma, 0.12 deg.
  for (int seed = 1; seed <= 8; ++seed) {
    const double h = bench_test::test_headings_deg()[static_cast<std::size_t>(seed) % 8];
    const Euler truth{h * deg, 0.0, 0.0};
    const auto id = static_cast<std::uint64_t>(700 + seed);
    const double warm = heading_error(start(ImuErrorModel{}, id, truth, Kind::warm), truth);
    const double quick = heading_error(
        start(ImuErrorModel{}, id, truth, Kind::restart, 300.0, rate_hz, 10.0), truth);
    const double soaked = heading_error(
        start(ImuErrorModel{}, id, truth, Kind::restart, 300.0, rate_hz, 14400.0), truth);
    EXPECT_NEAR(quick, warm, 0.05 * deg) << "seed " << seed;
    const double cold_shift = heading_error(start(ramp_only(), 1, truth, Kind::cold), truth) -
                              heading_error(start(ramp_only(), 1, truth, Kind::warm), truth);
    EXPECT_NEAR(soaked - warm, cold_shift, 0.12 * deg) << "seed " << seed;
  }
}

}  // namespace
