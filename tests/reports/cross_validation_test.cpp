// The slope calibration's leave-one-out check over many simulated calibrations of a healthy unit:
// how often it fails one by chance (docs/alignment.md, "Cross-validation"). Labelled "slow".
#include <cstdio>
#include <cstdlib>
#include <map>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/warmup.hpp"
#include "procedures/calibration.hpp"
#include "procedures/records.hpp"
#include "reports/report.hpp"
#include "tests/alignment/switched_imu.hpp"

namespace {

const alignment::Site site{bench_test::paper_latitude, 300.0};

// A simulated calibration as the store keeps it: each record's bins as points, its history and
// power-on temperature as its info.
struct StoredCalibration {
  std::vector<procedures::CalibrationPoint> points;
  std::map<std::size_t, procedures::CalibrationRecordInfo> info;
};

StoredCalibration stored(const std::vector<alignment::WarmupRecord>& records) {
  StoredCalibration s;
  for (std::size_t r = 0; r < records.size(); ++r) {
    for (const alignment::WarmupBin& b : records[r].bins) {
      procedures::CalibrationPoint p;
      p.record = r;
      p.argument = b.t_s;
      for (Eigen::Index a = 0; a < 3; ++a)
        p.bias[a] = b.error(a);
      p.samples = static_cast<std::uint64_t>(b.weight);
      s.points.push_back(p);
    }
    s.info[r] = {records[r].history, records[r].ambient_c};
  }
  return s;
}

// The cross-validation of one simulated calibration of `unit`. 4 s bins at 50 Hz hold the 200
// samples the store's bins need.
std::optional<reports::CrossValidation> calibrated(const devices::sim::ImuErrorModel& unit,
                                                   int seed) {
  bench_test::SlopeCalibrationPlan plan;
  plan.bin_s = 4.0;
  const auto records = bench_test::slope_calibration_records(
      unit, site, 3000 + static_cast<std::uint64_t>(seed), plan, bench_test::eq15_of(unit, site));
  const StoredCalibration s = stored(records);
  const alignment::WarmupFit fit =
      alignment::fit_warmup(procedures::warmup_records(s.points, s.info));
  EXPECT_EQ(fit.status, alignment::Status::ok) << seed;
  if (fit.status != alignment::Status::ok) return std::nullopt;
  const procedures::CoefficientSet set =
      procedures::slope_coefficient_set(fit.set, "SIM-0001", "step slope");
  return reports::cross_validate(s.points, s.info, set, alignment::Euler{}, site, 0.05);
}

TEST(CrossValidationStatistics, AHealthyUnitFailsByChanceRarely) {
  // The shipped calibration (0, 20 and 40 C; two cold starts and four restarts at each) of the
  // shipped unit, 24 IMU seeds (BENCH_CROSS_VALIDATION_SEEDS sets another count, for a longer
  // measurement).
  const char* given = std::getenv("BENCH_CROSS_VALIDATION_SEEDS");
  const int seeds = given != nullptr ? std::atoi(given) : 24;
  const devices::sim::ImuErrorModel unit;
  int failed = 0;
  int cold_rows = 0;
  int failed_rows = 0;
  double rms_sum = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const auto cv = calibrated(unit, seed);
    ASSERT_TRUE(cv) << seed;
    failed += cv->verdict == procedures::Outcome::fail ? 1 : 0;
    rms_sum += cv->rms_worst_heading_deg;
    for (const auto& row : cv->rows) {
      if (!row.cold) continue;
      ++cold_rows;
      failed_rows += row.outcome == procedures::Outcome::fail ? 1 : 0;
    }
  }
  std::printf(
      "[          ] leave-one-out: %d of %d healthy calibrations failed, %d of %d cold "
      "starts; mean RMS worst heading %.4f deg\n",
      failed, seeds, failed_rows, cold_rows, rms_sum / seeds);
  RecordProperty("false_fails", failed);
  // Each start's limit leaves 1 % over a calibration's cold starts (F(2, dof)), and the RMS
  // worst heading, about 0.02 deg here, is far inside the 0.05 deg accuracy: of 24, none is
  // expected and 2 would happen with under 3 % probability at the stated rate.
  EXPECT_LE(failed, 2);
}

TEST(CrossValidationStatistics, AUnitWhoseWarmupTheModelCannotFollowFails) {
  // A warm-up 40 % larger at 0 and 40 C than the linear ambient terms through 0, 20 and 40 C
  // allow (an ambient curvature of 1e-3 /deg C^2): the held-out starts keep 0.1 deg and more,
  // beyond the heading accuracy and, at some, beyond what their peers' scatter allows.
  devices::sim::ImuErrorModel unit;
  unit.warmup_ambient_curvature = 1e-3;
  for (int seed = 1; seed <= 4; ++seed) {
    const auto cv = calibrated(unit, seed);
    ASSERT_TRUE(cv) << seed;
    EXPECT_EQ(cv->verdict, procedures::Outcome::fail) << seed;
    EXPECT_GT(cv->rms_worst_heading_deg, 0.05) << seed;
  }
}

}  // namespace
