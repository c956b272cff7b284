// Eq. 16 over simulated units whose thermal constants differ from the shipped one's and from
// each other (docs/imu-model.md, "Units"), calibrated and compensated the way the bench does it.
// Labelled "slow" (a release build only).
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/compensation.hpp"
#include "alignment/fine_alignment.hpp"
#include "alignment/warmup.hpp"
#include "tests/alignment/switched_imu.hpp"

namespace {

using alignment::deg;
using alignment::Euler;
using alignment::ImuSample;
using bench_test::SwitchedImu;
using devices::sim::ImuErrorModel;

const alignment::Site site{bench_test::paper_latitude, 300.0};
constexpr double rate_hz = 50.0;

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v)
    s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v)
    s += x;
  return s / static_cast<double>(v.size());
}

double heading_error(std::vector<ImuSample> samples, const Euler& truth,
                     const alignment::ImuCompensation& c,
                     const std::optional<alignment::WarmupArgument>& argument) {
  alignment::compensate(samples, c, argument);
  const auto r = alignment::align(samples, site);
  EXPECT_EQ(r.status, alignment::Status::ok);
  return alignment::wrap_pi(r.attitude.heading - truth.heading) / deg;
}

struct UnitFigures {
  std::vector<double> cold_minus_warm;                       // compensated, deg
  std::vector<double> raw_cold_minus_warm;                   // uncompensated
  std::map<double, std::vector<double>> restart_minus_warm;  // compensated, by off time
  alignment::ThermalConstants identified;
};

constexpr std::array<double, 4> restart_off_s{10.0, 300.0, 1200.0, 3600.0};

// The unit calibrated as calibrate-slope does it, then `seeds` pairs of starts that share a
// turn-on (the n-th turn-on of a seed draws the same errors and white noise, whatever came
// before: docs/imu-model.md): a cold start against the same turn-on preheated an hour, and a
// restart after each off time against the same turn-on preheated an hour after 10 s off.
// A lab lengthens the soak for a unit that keeps its warmth longer (the calibration says so).
double soak_of(const ImuErrorModel& unit) {
  return std::max(14400.0, 8.0 * unit.warmup_off_tau_s);
}

// Eq. 15 and the shipped slope calibration of the unit (bench_test::SlopeCalibrationPlan).
alignment::ImuCompensation calibrated(const ImuErrorModel& unit) {
  alignment::ImuCompensation c = bench_test::eq15_of(unit, site);
  bench_test::SlopeCalibrationPlan plan;
  plan.soak_s = soak_of(unit);
  const alignment::WarmupFit fit =
      alignment::fit_warmup(bench_test::slope_calibration_records(unit, site, 900, plan, c));
  EXPECT_EQ(fit.status, alignment::Status::ok);
  c.slope = fit.set;
  return c;
}

UnitFigures evaluate(const ImuErrorModel& unit, const alignment::ImuCompensation& c, int seeds,
                     double ambient_c) {
  UnitFigures f;
  f.identified = c.slope->thermal;
  const double soak_s = soak_of(unit);
  const auto aligned = [&](SwitchedImu& imu, const Euler& truth, bool compensated) {
    return [&, compensated](std::vector<ImuSample> samples) {
      const alignment::WarmupArgument a = imu.argument(*c.slope);
      EXPECT_EQ(alignment::slope_use(*c.slope, a, samples.front().t_s, 300.0),
                alignment::SlopeUse::applied);
      return heading_error(std::move(samples), truth, c,
                           compensated ? std::optional(a) : std::nullopt);
    };
  };
  for (int seed = 1; seed <= seeds; ++seed) {
    const double h = bench_test::test_headings_deg()[static_cast<std::size_t>(seed) % 8];
    const Euler truth{h * deg, 0.0, 0.0};
    const auto id = 1000 + static_cast<std::uint64_t>(seed);
    const auto fresh = [&] {
      SwitchedImu imu(unit, site, rate_hz, id, ambient_c);
      imu.off(soak_s, ambient_c);
      return imu;
    };
    SwitchedImu cold = fresh();
    const auto cold_window = cold.record(300.0, truth, ambient_c);
    SwitchedImu warm = fresh();
    warm.on(3600.0, ambient_c);
    const auto warm_window = warm.record(300.0, truth, ambient_c);
    const double warm_comp = aligned(warm, truth, true)(warm_window);
    f.cold_minus_warm.push_back(aligned(cold, truth, true)(cold_window) - warm_comp);
    f.raw_cold_minus_warm.push_back(aligned(cold, truth, false)(cold_window) -
                                    aligned(warm, truth, false)(warm_window));
    SwitchedImu second = fresh();
    second.on(3600.0, ambient_c);
    second.off(10.0, ambient_c);
    second.on(3600.0, ambient_c);
    const double second_warm = aligned(second, truth, true)(second.record(300.0, truth, ambient_c));
    for (const double off : restart_off_s) {
      SwitchedImu restart = fresh();
      restart.on(3600.0, ambient_c);
      restart.off(off, ambient_c);
      f.restart_minus_warm[off].push_back(
          aligned(restart, truth, true)(restart.record(300.0, truth, ambient_c)) - second_warm);
    }
  }
  return f;
}

// What a compensated start keeps against the same turn-on preheated an hour, 1 sigma [deg]:
// the slow drifts decorrelate over the hour (the gyros' Gauss-Markov, 0.0025 deg/h per axis,
// 0.011 deg of heading by eq. 14 at 29.5 deg, twice over: 0.0155 deg; the accelerometers',
// 2 micro-g with 900 s, 0.006 deg), and the turn-on's own warm-up departs from the mean one by
// its spread, 4.6 % of the raw cold-start shift.
double floor_deg(double raw_rms_deg) {
  return std::hypot(std::hypot(0.0155, 0.006), 0.046 * raw_rms_deg);
}

void print(const std::string& name, const ImuErrorModel& unit, const UnitFigures& f) {
  std::printf(
      "[          ] %-26s inner %4.0f/%4.0f s (identified %4.0f/%4.0f), rise %.2f C: cold-warm "
      "raw %.3f, compensated mean %+.4f rms %.4f; restarts",
      name.c_str(), unit.warmup_tau_s, unit.warmup_off_tau_s, f.identified.on_tau_s,
      f.identified.off_tau_s, unit.self_heating_c, rms(f.raw_cold_minus_warm),
      mean(f.cold_minus_warm), rms(f.cold_minus_warm));
  for (const auto& [off, v] : f.restart_minus_warm)
    std::printf(" %.0f s %+.4f/%.4f", off, mean(v), rms(v));
  std::printf("\n");
}

// The checks of one unit's figures over `seeds` pairs. A sample rms of 12 is known to 20 %: 1.6
// times the floor is 3 of those. The mean may be off by 3 sigma / sqrt(12) of the floor, plus what
// the fit leaves of the mean warm-up: six cold starts fix it to 4.6 % / sqrt(6) = 1.9 % of the
// raw shift.
void check(const std::string& name, const UnitFigures& f, int seeds) {
  const double raw = rms(f.raw_cold_minus_warm);
  const double floor = floor_deg(raw);
  EXPECT_GT(raw, 0.2) << name;  // the warm-up is there to be compensated
  EXPECT_LT(rms(f.cold_minus_warm), 1.6 * floor) << name;
  EXPECT_LT(std::abs(mean(f.cold_minus_warm)), 3.0 * floor / std::sqrt(seeds) + 0.019 * raw)
      << name;
  for (const auto& [off, v] : f.restart_minus_warm) {
    EXPECT_LT(rms(v), 1.6 * floor) << name << ", restart after " << off << " s";
    EXPECT_LT(std::abs(mean(v)), 3.0 * floor / std::sqrt(seeds) + 0.019 * raw)
        << name << ", restart after " << off << " s";
  }
}

constexpr int seeds = 12;

TEST(WarmupRobustness, UnitsWhoseThermalConstantsDifferAreCompensatedToTheirFloor) {
  // The grid of the issue: the inner state's time constants, powered and unpowered, at 0.5x and
  // 4x the self-heating's (600 s), each way, and a steady rise of 0.7 and 2 deg C; then units
  // drawn over the ranges of docs/imu-model.md. Each is calibrated and compensated as the bench
  // does it: nothing of the unit's constants is given to the fit.
  std::vector<std::pair<std::string, ImuErrorModel>> units;
  for (const double on : {0.5, 4.0}) {
    for (const double off : {0.5, 4.0}) {
      for (const double rise : {0.7, 2.0}) {
        ImuErrorModel m;
        m.warmup_tau_s = on * m.self_heating_tau_s;
        m.warmup_off_tau_s = off * m.self_heating_tau_s;
        m.self_heating_c = rise;
        char name[64];
        std::snprintf(name, sizeof name, "on %.1fx off %.1fx rise %.1f", on, off, rise);
        units.emplace_back(name, m);
      }
    }
  }
  for (int u = 1; u <= 4; ++u)
    units.emplace_back("drawn unit " + std::to_string(u), ImuErrorModel{}.drawn_unit(u));
  for (const auto& [name, unit] : units) {
    const UnitFigures f = evaluate(unit, calibrated(unit), seeds, 20.0);
    print(name, unit, f);
    check(name, f, seeds);
  }
}

TEST(WarmupRobustness, TheShippedUnitAcrossAmbientsAndChamberOffsets) {
  // Calibrated at 0, 20 and 40 deg C, compensated at those and between them; and at 20 deg C
  // with the chamber's air 0.1 deg C off (a controller regulating on a reading that far off):
  // eq. 16 reads no chamber, so only the unit's own ambient moves, by 0.1 deg C, and with it the
  // ambient terms' 0.3 %/deg C of the warm-up: 1e-4 deg.
  const ImuErrorModel unit;
  const alignment::ImuCompensation c = calibrated(unit);
  std::map<double, UnitFigures> at;
  for (const double ambient : {0.0, 10.0, 19.9, 20.0, 20.1, 30.0, 40.0}) {
    at[ambient] = evaluate(unit, c, seeds, ambient);
    char name[64];
    std::snprintf(name, sizeof name, "shipped unit at %.1f C", ambient);
    print(name, unit, at[ambient]);
    check(name, at[ambient], seeds);
  }
  for (const double off : {19.9, 20.1}) {
    const double shift = mean(at[off].cold_minus_warm) - mean(at[20.0].cold_minus_warm);
    std::printf(
        "[          ] air 0.1 deg C off (%.1f C): compensated cold - warm moves by %+.5f deg\n",
        off, shift);
    // The same seeds: the data differ by the 0.1 deg C alone (its thermal bias through eq. 15's
    // residual slope, and the ambient terms): under 0.002 deg.
    EXPECT_LT(std::abs(shift), 0.002) << off;
  }
}

}  // namespace
