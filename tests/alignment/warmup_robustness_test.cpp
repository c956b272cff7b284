// Eq. 16 over simulated units whose thermal constants differ from the shipped one's and from
// each other (docs/imu-model.md, "Units"), calibrated and compensated the way the bench does it.
// Labelled "slow" (a release build only).
#include <cmath>
#include <array>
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
UnitFigures evaluate(const ImuErrorModel& unit, int seeds, double ambient_c) {
  UnitFigures f;
  alignment::ImuCompensation c = bench_test::eq15_of(unit, site);
  bench_test::SlopeCalibrationPlan plan;
  // A lab lengthens the soak for a unit that keeps its warmth longer (the calibration says so).
  const double soak_s = std::max(14400.0, 8.0 * unit.warmup_off_tau_s);
  plan.soak_s = soak_s;
  const auto records = bench_test::slope_calibration_records(unit, site, 900, plan, c);
  const alignment::WarmupFit fit = alignment::fit_warmup(records);
  EXPECT_EQ(fit.status, alignment::Status::ok);
  c.slope = fit.set;
  f.identified = fit.set.thermal;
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

TEST(WarmupRobustness, Experiment) {
  std::vector<std::pair<std::string, ImuErrorModel>> units{{"shipped", ImuErrorModel{}}};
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
    units.emplace_back("drawn " + std::to_string(u), ImuErrorModel{}.drawn_unit(u));
  for (const auto& [name, unit] : units) {
    const UnitFigures f = evaluate(unit, 12, 20.0);
    std::printf("%s: inner %.0f/%.0f s (identified %.0f/%.0f), heat %.2f C %.0f s\n",
                name.c_str(), unit.warmup_tau_s, unit.warmup_off_tau_s, f.identified.on_tau_s,
                f.identified.off_tau_s, unit.self_heating_c, unit.self_heating_tau_s);
    std::printf("  cold-warm: raw mean %+.4f rms %.4f; compensated mean %+.4f rms %.4f\n",
                mean(f.raw_cold_minus_warm), rms(f.raw_cold_minus_warm), mean(f.cold_minus_warm),
                rms(f.cold_minus_warm));
    for (const auto& [off, v] : f.restart_minus_warm)
      std::printf("  restart after %.0f s: mean %+.4f rms %.4f\n", off, mean(v), rms(v));
  }
}

}  // namespace
