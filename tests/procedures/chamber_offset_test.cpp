// The issue a chamber's air reading used to cause eq. 16 (docs/alignment.md): the same campaign,
// the chamber's controller reading its air 0.1 deg C high and then low (its stable band's
// order, a reading count), on the simulated bench. Eq. 16 reads no chamber: the slope
// calibration and every compensated cold start come out alike, and eq. 16 is applied to all of
// them. Labelled "slow" (two short calibrations and series, release only).
#include <cmath>
#include <cstdio>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "procedures/store.hpp"
#include "tests/procedures/campaign_fixture.hpp"

namespace {

using namespace campaign_test;

// Eq. 15 from a short profile, eq. 16 at 20 deg C (two cold starts, restarts after 10 s and
// 10 min), then three cold starts at three headings.
constexpr const char* campaign_text = R"yaml(name: chamber-offset
steps:
  - kind: calibrate-temperature
    name: temperature
    ambient_c: 20
    preheat_s: 600
    profile_c: [30, 10]
    dwell_s: 600
  - kind: calibrate-slope
    name: slope
    temperatures_c: [20]
    starts_per_temperature: 2
    record_s: 900
    restart_off_s: [10, 600]
    restart_record_s: 300
  - kind: series
    name: cold
    start: cold
    positions: [{outer_deg: 0}, {outer_deg: 90}, {outer_deg: 210}]
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none, temperature+slope]
)yaml";

struct OffsetRun {
  std::map<std::size_t, double> compensated_error_deg;  // by trial
  std::map<std::size_t, double> raw_error_deg;
  double on_tau_s = 0.0;  // the slope set's powered time constant
};

OffsetRun run_with_offset(double offset_c) {
  TempDir dir;
  const fs::path campaign = dir.path() / "campaign.yaml";
  test_text::write_text(campaign, campaign_text);
  devices::config::SimulationConfig simulation;
  simulation.air_reading_offset_c = offset_c;
  const std::int64_t id = run_in_process(campaign, dir.path() / "run", 0.0, 50.0, simulation);
  procedures::Store store(dir.path() / "run" / "bench.sqlite");
  OffsetRun r;
  const auto slope = store.latest_coefficients("SIM-0001", procedures::CoefficientKind::slope);
  EXPECT_TRUE(slope);
  if (slope) r.on_tau_s = slope->thermal.on_tau_s;
  for (const procedures::TrialRecord& t : store.trials(id)) {
    for (const procedures::AlignmentRecord& a : t.alignments) {
      if (a.compensation == procedures::CompensationSet::none) {
        r.raw_error_deg[t.trial_index] = a.heading_error_deg;
        continue;
      }
      EXPECT_EQ(a.outcome, procedures::Outcome::pass) << offset_c << ": " << a.message;
      EXPECT_EQ(a.slope_use, alignment::SlopeUse::applied) << offset_c;
      r.compensated_error_deg[t.trial_index] = a.heading_error_deg;
    }
  }
  return r;
}

TEST(ChamberOffset, EqSixteenIsAppliedAndAgreesWhateverTheChambersReadingOffset) {
  const OffsetRun high = run_with_offset(0.1);
  const OffsetRun low = run_with_offset(-0.1);
  ASSERT_EQ(high.compensated_error_deg.size(), 3U);
  ASSERT_EQ(low.compensated_error_deg.size(), 3U);
  for (const auto& [trial, e] : high.compensated_error_deg) {
    const double other = low.compensated_error_deg.at(trial);
    std::printf(
        "[          ] cold start %zu: raw %+.4f / %+.4f deg, compensated %+.4f / %+.4f deg "
        "(air read 0.1 C high / low)\n",
        trial + 1, high.raw_error_deg.at(trial), low.raw_error_deg.at(trial), e, other);
    // The same seed: the two runs differ by the true air's 0.2 deg C alone (the controller
    // holds its reading), which moves the IMU's thermal bias through eq. 15's residual slope and
    // the warm-up's ambient dependence by a few 1e-4 deg, and the calibration's fit with it.
    // A gate switched off by the reading would leave the 0.3 deg of the raw ramp.
    EXPECT_NEAR(e, other, 0.01) << trial;
    EXPECT_GT(std::abs(high.raw_error_deg.at(trial)), 0.1) << trial;
  }
  // The short calibration pins the time constants loosely (one ambient, two restarts): they
  // may move by some per cent with the air, traded with the cubic, which keeps the correction.
  std::printf("[          ] powered time constant: %.0f / %.0f s\n", high.on_tau_s, low.on_tau_s);
}

}  // namespace
