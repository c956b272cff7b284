// The overnight campaign, configs/campaigns/paper-all.yaml, on the simulated bench: the report
// must show what the paper shows, for the reasons the simulation has. The checks compare the
// bench's results with eq. 14 applied to the simulator's own truth (its north-equivalent
// warm-up ramp, its gyro drift), with tolerances from the statistics of six runs; and the
// coefficients its calibrations fitted (the bench only ever saw the IMU's CAN frames) with the
// simulator's warm-up.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "alignment/attitude.hpp"
#include "alignment/compensation.hpp"
#include "alignment/error_theory.hpp"
#include "alignment/units.hpp"
#include "reports/report.hpp"
#include "tests/procedures/campaign_fixture.hpp"
#include "tests/procedures/simulated_truth.hpp"

namespace {

using namespace campaign_test;
using procedures::CompensationSet;
using procedures::Start;

// Eq. 14's ramp term for a cold start at heading `heading_deg`: the north component of the
// simulated bias's straight-line rate over the 300 s window [deg].
double eq14_cold_shift_deg(double heading_deg, const alignment::Site& site) {
  const BiasHistory h = cold_start_bias(20.0, 300.0, site);
  const Eigen::Vector3d rate_b = fitted_rate(h.t_s, h.bias);
  alignment::EquivalentErrors e;
  e.accel_bias_rate_n =
      alignment::dcm_from_euler({heading_deg * alignment::deg, 0.0, 0.0}) * rate_b;
  return alignment::heading_error_terms(e, site).north_ramp / alignment::deg;
}

const reports::SeriesReport& series(const reports::CampaignReport& r, const std::string& name,
                                    CompensationSet set) {
  for (const reports::SeriesReport& s : r.series) {
    if (s.name == name && s.compensation == set) return s;
  }
  throw std::runtime_error("no series " + name);
}

std::vector<double> errors(const reports::SeriesReport& s) {
  std::vector<double> e;
  for (const reports::TrialRow& t : s.trials) {
    if (t.outcome == procedures::Outcome::pass) e.push_back(t.error_deg);
  }
  return e;
}

// The compensated drift of the simulated IMU's accelerometers over the first 300 s after a cold
// start (a soak: all of its warm-up left) in chamber air at `ambient_c` [m/s^2], and the raw one.
std::pair<Eigen::Vector3d, Eigen::Vector3d> warm_up_drift(
    const alignment::ImuCompensation& compensation, double ambient_c, const alignment::Site& site) {
  const BiasHistory h = cold_start_bias(ambient_c, 300.0, site);
  const Eigen::Vector3d raw = h.bias.back() - h.bias.front();
  const alignment::WarmupCompensation& w = *compensation.slope;
  const auto left = [&](std::size_t i) -> Eigen::Vector3d {
    return h.bias[i] - alignment::temperature_bias(compensation, h.temp_c[i]) -
           w.bias(w.left_after(1.0, h.t_s[i]), h.temp_c.front());
  };
  return {left(h.bias.size() - 1) - left(0), raw};
}

TEST(PaperAll, ReportShowsThePapersFindingsForTheSimulationsReasons) {
  TempDir dir;
  const auto wall_start = std::chrono::steady_clock::now();
  const std::int64_t id = run_in_process(source("configs/campaigns/paper-all.yaml"), dir.path());
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  procedures::Store store(dir.path() / "bench.sqlite");
  const devices::config::BenchConfig bench = sim_bench();
  const procedures::Campaign campaign = procedures::load_campaign(
      source("configs/campaigns/paper-all.yaml"), bench::bench_setup(bench));
  const reports::CampaignReport report = reports::build_report(
      store, id,
      {.campaign = &campaign, .site = alignment::Site{bench.latitude_rad, bench.height_m}});
  ASSERT_EQ(report.campaign.state, procedures::CampaignState::complete);
  std::printf("[          ] paper-all: %.0f s simulated in %.1f s wall (%.0fx)\n",
              report.campaign.bench_duration_s, wall_s, report.campaign.bench_duration_s / wall_s);
  for (const reports::SeriesReport& s : report.series) {
    std::printf("[          ] %-12s %-18s n %zu mean %+.3f precision %.3f max %.3f\n",
                s.name.c_str(), procedures::to_string(s.compensation), s.statistics.n,
                s.statistics.mean_deg, s.statistics.precision_deg, s.statistics.max_abs_deg);
  }

  // Eq. 15's spread over the whole range: the paper has 3.7/8.5/6.5 mg before and about 0.5 mg
  // after. The simulated IMU's thermal bias is a few mg over -40..60 C, and what the cubic leaves
  // must be under the paper's 0.5 mg and a tenth of what it started from.
  ASSERT_FALSE(report.calibrations.empty());
  ASSERT_EQ(report.calibrations[0].kind, procedures::CoefficientKind::temperature);
  ASSERT_TRUE(report.spreads[0]);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const double before_mg = report.spreads[0]->before_mps2[axis] / (1e-3 * alignment::g0);
    const double after_mg = report.spreads[0]->after_mps2[axis] / (1e-3 * alignment::g0);
    std::printf("[          ] eq. 15 spread, axis %zu: %.3f mg before, %.3f mg after\n", axis,
                before_mg, after_mg);
    EXPECT_GT(before_mg, 1.0);
    EXPECT_LT(after_mg, 0.5);
    EXPECT_LT(after_mg, before_mg / 10.0);
  }

  const alignment::Site site{bench.latitude_rad, bench.height_m};
  // The calibrations: eq. 15 + 16 must take the warm-up drift of a cold start out to the level
  // the paper reports, about 1e-5 g over the 5-minute alignment, at every chamber temperature
  // the slope calibration visited. The raw warm-up is 1e-4 to 2e-4 g there. What is left: the
  // fit estimates the mean warm-up of six cold starts, each off by its turn-on spread (4 % of
  // amplitude, 3 % of time constant: 4.6 % of the change), so to 1.9 %, 3 sigma 5.7 %; plus
  // 2 micro-g of white noise in a 300 s slope. The ambient's 0.3 %/deg C (docs/imu-model.md)
  // is the fit's to model: no allowance for it.
  const alignment::ImuCompensation compensation =
      procedures::latest_compensation(store, "SIM-0001");
  ASSERT_TRUE(compensation.temperature && compensation.slope);
  for (const double ambient : {0.0, 20.0, 40.0}) {
    const auto [drift, raw] = warm_up_drift(compensation, ambient, site);
    const Eigen::Vector3d drift_ug = drift / alignment::g0 * 1e6;
    const Eigen::Vector3d raw_ug = raw / alignment::g0 * 1e6;
    std::printf(
        "[          ] cold start at %3.0f C: 300 s drift raw [%+.1f %+.1f %+.1f] ug, "
        "compensated [%+.2f %+.2f %+.2f] ug\n",
        ambient, raw_ug.x(), raw_ug.y(), raw_ug.z(), drift_ug.x(), drift_ug.y(), drift_ug.z());
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      const double tolerance_ug = 0.057 * std::abs(raw_ug(axis)) + 2.0;
      EXPECT_LE(std::abs(drift_ug(axis)), tolerance_ug)
          << "axis " << axis << " at " << ambient << " C";
      EXPECT_GT(std::abs(raw_ug(axis)), 5.0 * std::abs(drift_ug(axis)));
    }
  }

  // Six runs: the mean of the heading errors is known to sigma / sqrt(6), with sigma = 0.035 deg
  // for this IMU (a warm start's 0.029 deg of turn-on drift, bias instability and noise,
  // docs/imu-model.md; a compensated cold start adds the turn-on spread of its ramp, 4.6 % of
  // 0.4 deg): 0.014 deg. Four of those (0.057 deg) is a false alarm once in 15,000 campaigns. The
  // Kalman filter reaches 99.8 % of eq. 14's ramp term in 300 s (docs/alignment.md), and the
  // warm-up is an exponential, not the straight line eq. 14 assumes: another 0.02 deg.
  constexpr double sigma = 0.035;
  constexpr double mean_tolerance = 4.0 * sigma / 2.449 + 0.02;
  // Table 1: cold starts are off by eq. 14's ramp term, warm starts are not.
  const double predicted_0 = eq14_cold_shift_deg(0.0, site);
  const reports::SeriesReport& cold1 = series(report, "table1-cold", CompensationSet::none);
  const reports::SeriesReport& warm1 = series(report, "table1-warm", CompensationSet::none);
  std::printf(
      "[          ] Table 1: cold mean %+.3f deg, eq. 14 for the simulated ramp %+.3f deg; "
      "warm mean %+.3f deg\n",
      cold1.statistics.mean_deg, predicted_0, warm1.statistics.mean_deg);
  EXPECT_GT(std::abs(predicted_0), 0.25);  // the effect is there to be seen
  EXPECT_NEAR(cold1.statistics.mean_deg, predicted_0, mean_tolerance);
  EXPECT_NEAR(warm1.statistics.mean_deg, 0.0, mean_tolerance);
  // Table 1 as the paper ran it, with eq. 15: eq. 15 takes out the thermal curve's part of the
  // ramp (the sensor's self-heating through the thermal bias) and leaves the warm-up's, so the
  // cold-warm gap shrinks but stays near the paper's 0.27 deg; the warm starts do not move
  // (their sensor sits still at 21 C, where eq. 15 is flat).
  const reports::SeriesReport& cold1t = series(report, "table1-cold", CompensationSet::temperature);
  const reports::SeriesReport& warm1t = series(report, "table1-warm", CompensationSet::temperature);
  const double gap = cold1t.statistics.mean_deg - warm1t.statistics.mean_deg;
  std::printf("[          ] Table 1 with eq. 15: cold - warm %+.3f deg\n", gap);
  EXPECT_LT(std::abs(gap), std::abs(cold1.statistics.mean_deg - warm1.statistics.mean_deg));
  EXPECT_GT(std::abs(gap), 0.2);
  EXPECT_NEAR(warm1t.statistics.mean_deg, warm1.statistics.mean_deg, 0.005);

  // Table 2 at 90 deg: the same, on the other accelerometer, and compensation removes it.
  const double predicted_90 = eq14_cold_shift_deg(90.0, site);
  const reports::SeriesReport& raw2 = series(report, "table2-cold", CompensationSet::none);
  std::printf("[          ] Table 2: raw cold mean %+.3f deg, eq. 14 %+.3f deg\n",
              raw2.statistics.mean_deg, predicted_90);
  EXPECT_NEAR(raw2.statistics.mean_deg, predicted_90, mean_tolerance);

  // Tables 2 and 3 compensated (eq. 15 + 16): cold and warm pooled, 12 runs each. Both must be
  // near this IMU's sigma: a sample std of 12 lies within 0.41..1.73 times sigma with 99.9 %
  // probability (chi-square, 11 degrees of freedom).
  std::map<Start, std::vector<double>> pooled;
  for (const char* name : {"table2-cold", "table3-cold", "table2-warm", "table3-warm"}) {
    const reports::SeriesReport& s = series(report, name, CompensationSet::temperature_slope);
    for (const double e : errors(s))
      pooled[s.start].push_back(e);
  }
  for (const auto& [start, e] : pooled) {
    const reports::ErrorStatistics st = reports::error_statistics(e);
    std::printf("[          ] Tables 2+3 compensated %s: n %zu mean %+.3f precision %.3f\n",
                procedures::to_string(start), st.n, st.mean_deg, st.precision_deg);
    ASSERT_EQ(st.n, 12U);
    EXPECT_GT(st.precision_deg, 0.41 * sigma);
    EXPECT_LT(st.precision_deg, 1.73 * sigma);
    EXPECT_NEAR(st.mean_deg, 0.0, 4.0 * sigma / std::sqrt(12.0) + 0.02);
  }
  // The report's verdicts at the IMU's 0.05 deg: every warm series and every compensated cold
  // series passes (six runs of a fixed seed; a sample std of six reaches 0.05 deg from a sigma
  // of 0.035 once in about twenty series).
  for (const reports::SeriesReport& s : report.series) {
    if (s.start == Start::warm || s.compensation == CompensationSet::temperature_slope) {
      EXPECT_EQ(reports::series_verdict(s.statistics, 0.05), procedures::Outcome::pass)
          << s.name << " " << procedures::to_string(s.compensation);
    }
  }
  // Over the full circle the raw cold ramp is a sinusoid of the heading: its spread is the
  // ramp's size, an order above the compensated one.
  EXPECT_GT(series(report, "table3-cold", CompensationSet::none).statistics.precision_deg, 0.2);

  // report.json has what the issue asks of it.
  reports::write_report(report, dir.path());
  const nlohmann::json j = nlohmann::json::parse(read_text(dir.path() / "report.json"));
  EXPECT_GT(j["campaign"]["bench_duration_s"].get<double>(), 86400.0);
  EXPECT_GT(j["campaign"]["wall_duration_s"].get<double>(), 0.0);
  for (const nlohmann::json& s : j["series"]) {
    for (const char* key : {"name", "start", "compensation", "trials", "mean_error_deg",
                            "precision_deg", "max_abs_error_deg"}) {
      EXPECT_TRUE(s.contains(key)) << key;
    }
    for (const nlohmann::json& t : s["trials"]) {
      for (const char* key : {"position_deg", "heading_deg", "error_deg", "outcome"})
        EXPECT_TRUE(t.contains(key)) << key;
    }
  }
  ASSERT_EQ(j["calibrations"].size(), 2U);
  // The slope calibration's leave-one-out check, one row per record: six cold starts and twelve
  // restarts, and its verdict.
  ASSERT_TRUE(j["calibrations"][1].contains("cross_validation"));
  EXPECT_EQ(j["calibrations"][1]["cross_validation"]["records"].size(), 18U);
  EXPECT_EQ(j["calibrations"][1]["cross_validation"]["verdict"], "PASS");
  for (const nlohmann::json& c : j["calibrations"]) {
    ASSERT_EQ(c["axes"].size(), 3U);
    EXPECT_EQ(c["axes"][0]["coefficients"].size(), 4U);
    EXPECT_TRUE(c["axes"][0].contains("rms_residual"));
  }
}

}  // namespace
